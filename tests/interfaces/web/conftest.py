"""Fixtures of the web-interface tests: the chair's cell and scan, and sessions (tablet only,
or with the live robot) that are closed after each test (tests/web_sessions.py); each test's
outcome is kept on it (`failed`) for the teardown of fixtures shared by a module."""

from __future__ import annotations

from collections.abc import Callable, Iterator
from typing import Any

import pytest
from web_sessions import WebSession, live_session, web_session

_REPORTS = pytest.StashKey[dict[str, pytest.TestReport]]()


@pytest.hookimpl(wrapper=True, tryfirst=True)
def pytest_runtest_makereport(item: pytest.Item, call: pytest.CallInfo[None]) -> Any:
    """Keep the report of each phase (setup, call) on the test item."""
    report = yield
    item.stash.setdefault(_REPORTS, {})[report.when] = report
    return report


@pytest.fixture
def failed(request: pytest.FixtureRequest) -> Callable[[], bool]:
    """``failed()``, in a teardown: whether the test failed (in its set-up or body)."""
    return lambda: any(r.failed for r in request.node.stash.get(_REPORTS, {}).values())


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
