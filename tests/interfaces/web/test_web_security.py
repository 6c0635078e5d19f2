"""The front lets nothing through without the right token (pages, assets, every websocket)."""

from __future__ import annotations

import json
import urllib.error
import urllib.request

import pytest
import viser
import websockets.sync.client
from websockets.exceptions import InvalidStatus

from interfaces.web import Tokens, WebServer
from interfaces.web.auth import cookie_name, request_token


@pytest.fixture(scope="module")
def servers():
    first = WebServer(Tokens("P01"))
    second = WebServer(Tokens("P02"))
    first.publish({"page": "wait", "message": "P01's secret state"})
    yield first, second
    first.stop()
    second.stop()


def _get(url: str, cookie: str | None = None) -> tuple[int, bytes, str]:
    req = urllib.request.Request(url, headers={"Cookie": cookie} if cookie else {})
    try:
        with urllib.request.urlopen(req, timeout=10) as resp:
            return resp.status, resp.read(), resp.headers.get("Set-Cookie", "")
    except urllib.error.HTTPError as err:
        return err.code, err.read(), ""


def test_tokens_are_random_distinct_and_compared_exactly():
    a, b = Tokens("P01"), Tokens("P01")
    assert a.participant != b.participant and a.participant != a.console
    assert a.grants(a.participant, "participant")
    assert not a.grants(a.console, "participant") and not a.grants(a.participant, "console")
    assert not a.grants(None, "participant") and not a.grants("", "participant")
    assert not a.grants(a.participant[:-1], "participant")
    with pytest.raises(ValueError, match="must differ"):
        Tokens("P01", participant="x" * 20, console="x" * 20)
    assert request_token("/?token=abc", None, "participant") == "abc"
    assert request_token("/", f"{cookie_name('console')}=zz", "console") == "zz"
    assert request_token("/", f"{cookie_name('console')}=zz", "participant") is None


@pytest.mark.parametrize("page", ["/", "/scene/", "/projector/", "/console", "/nothing"])
def test_every_page_without_a_valid_token_is_403_and_empty(servers, page):
    first, second = servers
    base = f"http://127.0.0.1:{first.port}{page}"
    offered = [
        None,  # no token
        "wrong-token-0123456789",  # a wrong one
        second.tokens.participant,  # the second participant's, on the first one's session
        second.tokens.console,
    ]
    for token in offered:
        url = base if token is None else f"{base}?token={token}"
        status, body, cookie = _get(url)
        assert (status, body, cookie) == (403, b"forbidden", ""), (page, token)
    # the wrong role's token does not open the page either
    other = first.tokens.console if page != "/console" else first.tokens.participant
    assert _get(f"{base}?token={other}")[:2] == (403, b"forbidden")


def test_the_right_token_opens_the_page_and_sets_a_strict_cookie(servers):
    first, _ = servers
    status, body, cookie = _get(first.url("participant"))
    assert status == 200 and b"surfstudy session" in body
    assert f"{cookie_name('participant')}={first.tokens.participant}" in cookie
    assert "HttpOnly" in cookie and "SameSite=Strict" in cookie
    # the scene's viser client with the cookie alone
    status, body, _ = _get(
        f"http://127.0.0.1:{first.port}/scene/",
        cookie=f"{cookie_name('participant')}={first.tokens.participant}",
    )
    assert status == 200 and len(body) > 100_000  # viser's client
    status, body, _ = _get(first.url("console"))
    assert status == 200 and b"Session console" in body


def _ws(server, path, *, token=None, cookie=None, origin=None, subprotocols=None):
    headers = {}
    if cookie:
        headers["Cookie"] = cookie
    url = f"ws://127.0.0.1:{server.port}{path}" + (f"?token={token}" if token else "")
    return websockets.sync.client.connect(
        url, additional_headers=headers, origin=origin, subprotocols=subprotocols, open_timeout=10
    )


@pytest.mark.parametrize("path", ["/api", "/scene", "/projector", "/console/api"])
def test_every_websocket_without_a_valid_token_is_refused(servers, path):
    first, second = servers
    for token in (None, "wrong-token-0123456789", second.tokens.participant, second.tokens.console):
        with pytest.raises(InvalidStatus) as err:
            _ws(first, path, token=token).close()
        assert err.value.response.status_code == 403


def test_a_websocket_from_another_origin_is_refused(servers):
    first, _ = servers
    with pytest.raises(InvalidStatus):
        _ws(first, "/api", token=first.tokens.participant, origin="http://evil.example").close()


def test_the_api_socket_sends_the_state_only_with_the_token(servers):
    first, _ = servers
    with _ws(first, "/api", token=first.tokens.participant) as ws:
        state = json.loads(ws.recv(timeout=10))
    assert state["type"] == "state" and state["message"] == "P01's secret state"


def test_the_scene_socket_is_relayed_to_viser(servers):
    first, _ = servers
    first.tablet.scene.add_icosphere("/probe", radius=0.01)
    sub = f"viser-v{viser.__version__}"
    with _ws(first, "/scene", token=first.tokens.participant, subprotocols=[sub]) as ws:
        assert ws.subprotocol == sub
        first_message = ws.recv(timeout=10)  # viser greets every client
    assert first_message
