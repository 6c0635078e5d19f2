"""Undo / clear of contacts and undo of a crop from the tablet page, through the real runner.

`study.runner.run_session` runs a T-T session (steps contacts and edit only) with a
`BrowserParticipant` in headless Chromium on a small cloud (a 41 x 41 grid on the table top,
given to the runner as its environment): two taps, Undo -> one contact; Clear -> none; three
taps, Done; a rectangle crop, Undo crop -> the surface as it was. The store's events are the
check (what the runner applied), the page only the way in.
"""

from __future__ import annotations

import threading
from pathlib import Path

import numpy as np
import pytest
from chromium import ARGS, CHROMIUM, page_xy, sync_playwright_api, viser_camera

from interfaces import get_condition
from interfaces.participant import look_at_camera
from interfaces.web import BrowserParticipant, Tokens, WebServer
from study import Store
from study.commands.simulate import prepare
from study.runner import Environment, run_session

pytestmark = [pytest.mark.browser, pytest.mark.slow]


_g = np.mgrid[-0.2:0.2001:0.01, -0.2:0.2001:0.01].reshape(2, -1).T
GRID = np.c_[_g, np.zeros(len(_g))]
CAMERA = look_at_camera((0.0, -0.35, 0.45), (0.0, 0.0, 0.0), fov_deg=(69.0, 54.0), width=640)
PROTOCOL = """\
kind: study
title: undo in the browser (tests)
workpiece: chair
target: seat_area
sensor: hmd
task:
  tau: 0.01
  iterations_per_update: 20
  poisson_depth: 6
conditions: [T-T, H-H]
counterbalancing:
  design: latin
  seed: 0
steps: [contacts, edit]
questionnaires:
  after_each: []
participants: 1
"""


def _pixel(page, server, world: np.ndarray) -> tuple[float, float]:
    # the participant frames the scene on the cloud's mean (BrowserParticipant._centre)
    x, y = page_xy(page, viser_camera(server.tablet), GRID.mean(axis=0), world)[0]
    return float(x), float(y)


def test_undo_clear_and_undo_crop_from_the_page(tmp_path: Path) -> None:
    sync_api = sync_playwright_api()
    proto = tmp_path / "p.yaml"
    proto.write_text(PROTOCOL)
    study = prepare(None, str(proto), str(tmp_path / "s"), 1, 7)
    env = Environment(
        workpiece=None,
        target="seat_area",
        sensor="hmd",
        points=GRID,
        truth=np.ones(len(GRID), dtype=bool),
        scan_seed=0,
        cells={"cell": None},  # no validation step: no robot cell needed
        cameras={"T-T": CAMERA},
    )
    server = WebServer(Tokens("P01"))
    bp = BrowserParticipant(server, point_size_m=0.006, seed=0)
    result: dict = {}

    def runner() -> None:
        try:
            with Store.open(study) as store:
                result["out"] = run_session(store, "P01", get_condition("T-T"), bp, seed=1, env=env)
        except BaseException as exc:  # reported below
            result["error"] = exc

    thread = threading.Thread(target=runner, daemon=True)
    try:
        with sync_api.sync_playwright() as pw:
            browser = pw.chromium.launch(executable_path=CHROMIUM, args=ARGS)
            page = browser.new_page(viewport={"width": 800, "height": 640})
            page.goto(server.url())
            thread.start()
            page.wait_for_function("document.body.dataset.step === 'contacts'", timeout=60_000)
            page.wait_for_timeout(1500)  # first frames through SwiftShader

            def seq() -> int:
                return int(page.evaluate("Number(document.body.dataset.seq)"))

            def after(action) -> None:  # do it, wait until the runner asks again
                s = seq()
                action()
                page.wait_for_function(f"Number(document.body.dataset.seq) > {s}", timeout=60_000)

            def tap(i: int, j: int) -> None:
                after(lambda: page.mouse.click(*_pixel(page, server, GRID[i * 41 + j])))

            tap(20, 20)
            tap(10, 30)
            after(lambda: page.click("#btn-undo"))
            assert page.locator("#btn-clear").count() == 1  # one contact left
            after(lambda: page.click("#btn-clear"))
            # no contact: neither undo, clear nor done is offered
            assert page.locator("#btn-undo, #btn-clear, #btn-done").count() == 0
            for i, j in ((8, 8), (30, 12), (25, 32)):
                tap(i, j)
            after(lambda: page.click("#btn-done"))
            page.wait_for_function("document.body.dataset.step === 'edit'", timeout=60_000)
            page.wait_for_timeout(1000)
            x0, y0 = _pixel(page, server, np.array([-0.2, 0.2, 0.0]))
            x1, y1 = _pixel(page, server, np.array([-0.02, -0.2, 0.0]))

            def drag() -> None:
                page.mouse.move(x0, y0)
                page.mouse.down()
                page.mouse.move(x1, y1, steps=12)
                page.mouse.up()

            after(drag)
            after(lambda: page.click("#btn-undo_crop"))
            page.click("#btn-done")
            thread.join(60)
            browser.close()
    finally:
        server.stop()
    assert "error" not in result, result.get("error")
    assert result["out"]["contact_points"] == 3
    with Store.open(study, read_only=True) as store:
        ev = store.events()
    by = {t: list(ev[ev["type"] == t]["payload"]) for t in set(ev["type"])}
    taps = [np.asarray(p["points"]) for p in by["taps"]]
    assert len(taps) == 5
    np.testing.assert_allclose(taps[0], GRID[None, 20 * 41 + 20], atol=1e-4)
    assert by["undo_contacts"] == [{"removed": 1, "contacts": 1}]
    assert by["clear_contacts"] == [{"removed": 1, "contacts": 0}]
    assert "error" not in by
    (surface,) = by["surface"]
    (edit,) = by["edit"]
    (undo,) = by["undo_crop"]
    assert edit["area_m2"] < 0.8 * surface["area_m2"]
    assert undo["edits"] == 0 and undo["area_m2"] == surface["area_m2"]
