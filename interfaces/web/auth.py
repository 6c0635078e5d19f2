"""Access tokens of a browser session: who may see and do what.

viser has no authentication of its own (every websocket is accepted), so the web front in
`interfaces.web.server` checks a token on every HTTP request and every websocket upgrade before
anything reaches viser (design in docs/WEB.md). A token comes either in the URL
(``?token=...``, the printed link / QR code) or in the cookie the first page sets, so the
scene's assets and websockets carry it without putting it in every URL. Tokens are compared in
constant time.
"""

from __future__ import annotations

import hmac
import secrets
from dataclasses import dataclass, field
from http.cookies import CookieError, SimpleCookie
from typing import Literal
from urllib.parse import parse_qs, urlsplit

__all__ = ["ROLES", "Role", "Tokens", "cookie_header", "new_token", "request_token"]

Role = Literal["participant", "console"]
#: the roles a token grants: the participant's pages (tablet, projector) or the console
ROLES: tuple[Role, ...] = ("participant", "console")


def new_token() -> str:
    """A fresh random access token (32 bytes from `secrets`, URL-safe)."""
    return secrets.token_urlsafe(32)


@dataclass(frozen=True)
class Tokens:
    """The tokens of one session server: one for the participant's pages, one for the console."""

    participant_id: str
    participant: str = field(default_factory=new_token)
    console: str = field(default_factory=new_token)

    def __post_init__(self) -> None:
        for role in ROLES:
            value = getattr(self, role)
            if not isinstance(value, str) or len(value) < 16:
                raise ValueError(f"the {role} token must be a string of >= 16 characters")
        if hmac.compare_digest(self.participant, self.console):
            raise ValueError("the participant and console tokens must differ")

    def grants(self, token: str | None, role: Role) -> bool:
        """Whether ``token`` opens the pages of ``role`` (constant-time comparison)."""
        if role not in ROLES:
            raise ValueError(f"unknown role {role!r}; known: {', '.join(ROLES)}")
        if not token:
            return False
        return hmac.compare_digest(token.encode(), getattr(self, role).encode())


def cookie_name(role: Role) -> str:
    return f"surfstudy_{role}"


def request_token(path: str, cookie: str | None, role: Role) -> str | None:
    """The token a request offers for ``role``: ``?token=`` in the URL first, else the cookie."""
    query = parse_qs(urlsplit(path).query)
    if "token" in query:
        return query["token"][0]
    if cookie:
        try:
            jar = SimpleCookie(cookie)
        except CookieError:
            return None
        morsel = jar.get(cookie_name(role))
        if morsel is not None:
            return morsel.value
    return None


def cookie_header(role: Role, token: str) -> str:
    """``Set-Cookie`` value that keeps the token for the page's assets and websockets.

    HttpOnly (no script reads it), SameSite=Strict (no other site's page sends it, which also
    stops cross-site websocket hijacking), path /.
    """
    return f"{cookie_name(role)}={token}; Path=/; HttpOnly; SameSite=Strict"
