"""Fixtures of the web-interface tests: the chair's cell and scan, and sessions (tablet only,
or with the live robot) that are closed after each test (tests/web_sessions.py)."""

from __future__ import annotations

from collections.abc import Callable, Iterator
from typing import Any

import pytest
from web_sessions import WebSession, live_session, web_session


@pytest.fixture(scope="module")
def chair() -> tuple[Any, Any, Any]:
    """(workpiece, its seat-area work cell, an RGB-D scan's points)."""
    import robot
    import workpieces

    wp = workpieces.get("chair")
    return wp, robot.build_cell(wp, target="seat_area"), wp.scan("rgbd", seed=0).points


@pytest.fixture
def make_session() -> Iterator[Callable[..., WebSession]]:
    """``make_session(**BrowserParticipant kwargs)``: a tablet session, closed after the test."""
    made: list[WebSession] = []

    def make(participant: str = "P01", **kwargs: Any) -> WebSession:
        made.append(web_session(participant, **kwargs))
        return made[-1]

    yield make
    for s in made:
        s.close()


@pytest.fixture
def make_live(chair) -> Iterator[Callable[..., WebSession]]:
    """``make_live(**LiveRobot kwargs)``: a session with the live robot on the chair cell,
    closed (robot threads joined) after the test."""
    made: list[WebSession] = []
    wp, cell, _ = chair

    def make(**kwargs: Any) -> WebSession:
        made.append(live_session(wp, cell, **kwargs))
        return made[-1]

    yield make
    for s in made:
        s.close()
