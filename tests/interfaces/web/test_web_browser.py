"""The tablet, projector and console pages in headless Chromium (Playwright, SwiftShader WebGL).

A `BrowserParticipant` is driven as the runner drives it (each call in a thread, blocking
until the browser answers); the tests tap and drag where known points appear on the client's
canvas (projected with the client's own camera) and check what comes back and what is drawn.
Small clouds: software WebGL on two shared cores is slow.
"""

from __future__ import annotations

import os
import time
from concurrent.futures import Future, ThreadPoolExecutor
from pathlib import Path

import numpy as np
import pytest
from chromium import ARGS, CHROMIUM, page_xy, sync_playwright_api, viser_camera
from web_sessions import Calls, wait_until

import segmentation
from interfaces import get_condition
from interfaces.participant import Done, View, look_at_camera
from interfaces.web import BrowserParticipant, ProjectorConfig, Tokens, WebServer
from interfaces.web.console import SessionConsole
from interfaces.web.scene import INLIER

pytestmark = [pytest.mark.browser, pytest.mark.slow]


TT = get_condition("T-T")
# a 41 x 41 grid, 1 cm apart, on the table top z = 0 (1681 points)
_g = np.mgrid[-0.2:0.2001:0.01, -0.2:0.2001:0.01].reshape(2, -1).T
GRID = np.c_[_g, np.zeros(len(_g))]
CAMERA = look_at_camera((0.0, -0.35, 0.45), (0.0, 0.0, 0.0), fov_deg=(69.0, 54.0), width=640)
PROJECTOR = {
    "K": [[500.0, 0.0, 320.0], [0.0, 500.0, 200.0], [0.0, 0.0, 1.0]],
    "T_world_projector": [[1, 0, 0, 0.02], [0, -1, 0, 0.01], [0, 0, -1, 0.9], [0, 0, 0, 1]],
    "width": 640,
    "height": 400,
}


@pytest.fixture(scope="module")
def pw_browser():
    sync_api = sync_playwright_api()
    with sync_api.sync_playwright() as pw:
        browser = pw.chromium.launch(executable_path=CHROMIUM, args=ARGS)
        yield browser
        browser.close()


@pytest.fixture(scope="module")
def served():
    """The module's server and participant (one page loads the scene once for every test)."""
    server = WebServer(Tokens("P01"))
    projector = ProjectorConfig.from_mapping(PROJECTOR)
    bp = BrowserParticipant(server, projector=projector, point_size_m=0.006, seed=0)
    yield server, bp
    server.stop()


@pytest.fixture
def session(served):
    """(server, participant, the test's own call pool). Each test starts as if first in the
    module (xdist gives a module's tests to both workers, each with its own page): no page
    input left over from an earlier test, and the call a failed test left waiting is aborted
    after it, so the next test's call does not queue behind it."""
    server, bp = served
    while not server.participant_actions.empty():
        server.participant_actions.get_nowait()
    pool = Calls()
    yield server, bp, pool
    try:
        pool.end(bp)
    finally:
        pool.shutdown(wait=False, cancel_futures=True)


@pytest.fixture(scope="module")
def _module_page(pw_browser, served):
    server, _ = served
    pg = pw_browser.new_page(viewport={"width": 800, "height": 640})
    pg.goto(server.url())
    yield pg
    pg.close()


@pytest.fixture
def page(_module_page, failed):
    """The module's tablet page; reloaded after a failed test (its scene client as new)."""
    yield _module_page
    if failed():
        _module_page.mouse.up()  # a drag the failure interrupted
        _module_page.reload()


@pytest.fixture(scope="module")
def screens(tmp_path_factory) -> Path:
    """Where the step screenshots go (SURFSTUDY_SCREENSHOTS=DIR keeps them)."""
    keep = os.environ.get("SURFSTUDY_SCREENSHOTS")
    if keep:
        Path(keep).mkdir(parents=True, exist_ok=True)
        return Path(keep)
    return tmp_path_factory.mktemp("screens")


def _shot(page, screens: Path, name: str, *, check: bool = True) -> np.ndarray:
    """Save a screenshot of the page and return it as (H, W, 3) uint8; it must not be blank."""
    import io

    from PIL import Image

    png = page.screenshot(path=str(screens / f"{name}.png"))
    img = np.asarray(Image.open(io.BytesIO(png)).convert("RGB"))
    if check:
        assert img.reshape(-1, 3).std(axis=0).max() > 5, f"screenshot {name} is blank"
    return img


def _drawn(page, screens: Path, name: str, ok, settle: int = 40, timeout: float = 30.0):
    """`_shot` once ``ok(shot)`` holds and (``settle`` > 0) the shot agrees with the one 0.3 s
    before it to ``settle`` pixels (the page has drawn all it was sent); after ``timeout`` s
    the last one (the test's asserts say what is missing). It must not be blank."""
    last, t0 = _shot(page, screens, name, check=False), time.monotonic()
    while time.monotonic() - t0 < timeout:
        page.wait_for_timeout(300)
        now = _shot(page, screens, name, check=False)
        diff = int((np.abs(now.astype(int) - last.astype(int)).max(axis=2) > 40).sum())
        last = now
        if ok(now) and (settle <= 0 or diff <= settle):
            break
    assert last.reshape(-1, 3).std(axis=0).max() > 5, f"screenshot {name} is blank"
    return last


def _count(img: np.ndarray, colour, tol: int = 30) -> int:
    return int((np.abs(img.astype(int) - np.array(colour)).max(axis=2) <= tol).sum())


def _yellow(img: np.ndarray) -> int:
    """Pixels of the (shaded) yellow surface: red and green high, blue well below."""
    r, g, b = (img[:, :, i].astype(int) for i in range(3))
    return int(((r > 150) & (g > 140) & (b < 0.7 * g)).sum())


def _canvas_pixel(page, server, world: np.ndarray) -> tuple[float, float]:
    """Page coordinates where a world point appears in the scene iframe (client's camera)."""
    # the participant frames the scene on the cloud's mean
    x, y = page_xy(page, viser_camera(server.tablet), GRID.mean(axis=0), world)[0]
    return float(x), float(y)


def _wait(fut: Future, timeout: float = 30.0):
    return fut.result(timeout=timeout)


def _wait_page(page, what: str, timeout_ms: int = 30000) -> None:
    page.wait_for_function(what, timeout=timeout_ms)


def _show(page, bp, pool, call, *args, until: str = "true") -> Future:
    """Make the runner's ``call(*args)`` and wait until the page shows the state it published
    (its seq: an earlier test's page may look the same) and ``until`` holds on the page."""
    seq0 = bp.page["seq"]
    fut = pool.submit(call, *args)
    wait_until(lambda: bp.page["seq"] > seq0 or fut.done(), 30, "the call's page state")
    if fut.done():
        fut.result()  # the call's own error
    _wait_page(page, f"Number(document.body.dataset.seq) >= {bp.page['seq']} && ({until})")
    return fut


def _scene_ready(server) -> None:
    """Wait until the page's scene client is connected and has reported its camera: a tap
    before that is lost (nothing on the page takes it yet)."""
    viser_camera(server.tablet)


def test_a_page_without_the_token_gets_nothing(pw_browser, session, screens):
    server, _, _ = session
    pg = pw_browser.new_page()
    try:
        resp = pg.goto(f"http://127.0.0.1:{server.port}/")
        assert resp.status == 403 and pg.content().count("forbidden") == 1
        resp = pg.goto(f"http://127.0.0.1:{server.port}/scene/?token=not-the-token-123456")
        assert resp.status == 403
        assert "viser" not in pg.content().lower()
    finally:
        pg.close()


def test_taps_add_the_tapped_points_and_the_highlight_follows(page, session, screens):
    server, bp, pool = session
    view = View("contacts", TT, np.empty((0, 3)), object_points=GRID, camera=CAMERA)
    fut = _show(
        page, bp, pool, bp.contacts, view, until="document.body.dataset.step === 'contacts'"
    )
    _scene_ready(server)
    page.wait_for_timeout(1500)  # first frames through SwiftShader
    before = _shot(page, screens, "s1_cloud")
    assert _count(before, INLIER) == 0
    targets = [GRID[20 * 41 + 20], GRID[10 * 41 + 30], GRID[30 * 41 + 5]]
    contacts = []
    seq = 0
    for i, target in enumerate(targets):
        if i:
            view = View(
                "contacts",
                TT,
                np.array(contacts),
                object_points=GRID,
                inlier_mask=GRID[:, 0] < 0.0,
                camera=CAMERA,
            )
            fut = pool.submit(bp.contacts, view)
            _wait_page(page, f"Number(document.body.dataset.seq) > {seq}")
        seq = int(page.evaluate("Number(document.body.dataset.seq)"))
        x, y = _canvas_pixel(page, server, target)
        page.mouse.click(x, y)
        got = _wait(fut)
        assert got.source == "tablet"
        np.testing.assert_allclose(got.points, target[None, :])
        contacts.append(target)
    # show the last state: the inliers (x < 0) highlighted, three contacts
    view = View(
        "contacts",
        TT,
        np.array(contacts),
        object_points=GRID,
        inlier_mask=GRID[:, 0] < 0,
        camera=CAMERA,
    )
    fut = _show(page, bp, pool, bp.contacts, view, until="!!document.querySelector('#btn-done')")
    deadline = time.monotonic() + 20
    while True:
        after = _shot(page, screens, "s1_highlight")
        if _count(after, INLIER) > 200 or time.monotonic() > deadline:
            break
        page.wait_for_timeout(300)
    assert _count(after, INLIER) > 200
    # the highlighted half is the left half of the screen (x < 0 is left from this camera)
    box = page.locator("#scene").bounding_box()
    mid = int(box["x"] + box["width"] / 2)
    blue = np.abs(after.astype(int) - np.array(INLIER)).max(axis=2) <= 30
    assert blue[:, :mid].sum() > 20 * blue[:, mid:].sum()
    page.click("#btn-done")
    assert isinstance(_wait(fut), Done)


def test_a_tap_in_the_edit_step_or_on_nothing_adds_no_contact(page, session):
    server, bp, pool = session
    view = View("contacts", TT, np.empty((0, 3)), object_points=GRID, camera=CAMERA)
    fut = _show(
        page, bp, pool, bp.contacts, view, until="document.body.dataset.step === 'contacts'"
    )
    _scene_ready(server)  # first on its page (xdist), the scene client may still be loading
    box = page.locator("#scene").bounding_box()
    page.mouse.click(box["x"] + 15, box["y"] + box["height"] - 15)  # the table corner: no point
    _wait_page(page, "document.getElementById('status').textContent.includes('No point')")
    assert not fut.done()
    # no contact yet, so no Done button: a Done message sent anyway is refused by the server
    assert page.locator("#btn-done").count() == 0
    assert bp._check({"type": "action", "name": "done", "seq": bp.page["seq"]}) is not None
    x, y = _canvas_pixel(page, server, GRID[20 * 41 + 20])
    page.mouse.click(x, y)
    np.testing.assert_allclose(_wait(fut).points, GRID[None, 20 * 41 + 20])


def _plane_mesh(n: int = 21) -> segmentation.SurfaceMesh:
    g = np.mgrid[-0.15 : 0.15 : n * 1j, -0.15 : 0.15 : n * 1j].reshape(2, -1).T
    v = np.c_[g, np.full(len(g), 0.001)]
    tris = []
    for i in range(n - 1):
        for j in range(n - 1):
            a = i * n + j
            tris += [[a, a + n, a + 1], [a + 1, a + n, a + n + 1]]
    normals = np.tile([0.0, 0.0, 1.0], (len(v), 1))
    return segmentation.SurfaceMesh(v, np.array(tris), normals)


def test_a_rectangle_removes_the_surface_under_it(page, session, screens):
    server, bp, pool = session
    mesh = _plane_mesh()
    view = View("edit", TT, np.empty((0, 3)), object_points=GRID, surface=mesh, camera=CAMERA)
    fut = _show(page, bp, pool, bp.edit, view, until="document.body.dataset.step === 'edit'")
    _scene_ready(server)
    full = _drawn(page, screens, "s2_surface", lambda img: _yellow(img) > 1000)
    yellow_before = _yellow(full)
    assert yellow_before > 1000
    # drag over the surface's left half (x in [-0.2, -0.02])
    x0, y0 = _canvas_pixel(page, server, np.array([-0.2, 0.2, 0.0]))
    x1, y1 = _canvas_pixel(page, server, np.array([-0.02, -0.2, 0.0]))
    page.mouse.move(x0, y0)
    page.mouse.down()
    page.mouse.move(x1, y1, steps=12)
    page.mouse.up()
    edit = _wait(fut)
    assert edit.screen_rect is not None and edit.camera is not None
    cropped = segmentation.crop(mesh, screen_rect=edit.screen_rect, camera=edit.camera)
    # everything left of x = -0.03 (with the rect's edge and the triangle rule) went
    assert cropped.vertices[:, 0].min() > -0.04
    assert cropped.vertices[:, 0].max() == pytest.approx(0.15)
    view = View("edit", TT, np.empty((0, 3)), object_points=GRID, surface=cropped, camera=CAMERA)
    fut = _show(page, bp, pool, bp.edit, view, until="document.body.dataset.step === 'edit'")
    deadline = time.monotonic() + 20
    while True:
        after = _shot(page, screens, "s2_cropped")
        if _yellow(after) < 0.75 * yellow_before or time.monotonic() > deadline:
            break
        page.wait_for_timeout(300)
    assert _yellow(after) < 0.75 * yellow_before
    page.click("#btn-done")
    assert isinstance(_wait(fut), Done)


def test_the_questionnaire_refuses_incomplete_submits_and_resumes_after_reload(
    page, session, screens
):
    _, bp, pool = session
    items = ["mental", "physical", "temporal", "performance", "effort", "frustration"]
    fut = _show(
        page,
        bp,
        pool,
        bp.answer,
        "tlx",
        items,
        until="document.body.dataset.page === 'questionnaire'",
    )
    assert page.is_disabled("#submit")
    values = {"mental": 35, "physical": 80, "temporal": 5, "performance": 50, "effort": 100}
    for name, v in values.items():
        page.fill(f"input[name={name}]", str(v))
    assert page.is_disabled("#submit")  # frustration untouched
    _shot(page, screens, "questionnaire_incomplete")
    # a submit forced past the disabled button is refused by the server, naming what is missing
    page.evaluate("surfstudySubmitRaw({mental: 35})")
    _wait_page(page, "(document.body.dataset.error || '').includes('unanswered')")
    assert not fut.done()
    page.reload()  # entries survive a reload
    _wait_page(page, "document.body.dataset.page === 'questionnaire'")
    assert page.input_value("input[name=physical]") == "80"
    page.fill("input[name=frustration]", "15")
    assert page.is_enabled("#submit")
    page.click("#submit")
    got = _wait(fut)
    assert got == {**{k: float(v) for k, v in values.items()}, "frustration": 15.0}


def test_ueq_page_has_26_differentials_and_needs_every_one(page, session):
    _, bp, pool = session
    fut = _show(
        page,
        bp,
        pool,
        bp.answer,
        "ueq",
        None,
        until="document.body.dataset.page === 'questionnaire' && document.querySelectorAll('#q-form .item').length === 26",
    )
    first = page.locator("#q-form .item").first
    assert first.locator(".end.left").inner_text() == "annoying"
    assert first.locator(".end.right").inner_text() == "enjoyable"
    assert first.locator("input[type=radio]").count() == 7
    for i in range(1, 27):
        if i != 13:
            page.check(f"input[name='{i}'][value='{1 + i % 7}']")
    assert page.is_disabled("#submit")
    page.check("input[name='13'][value='4']")
    page.click("#submit")
    got = _wait(fut)
    assert got["13"] == 4.0 and got["1"] == 2.0 and len(got) == 26


def test_the_projector_page_paints_contacts_where_the_calibration_says(
    pw_browser, session, screens
):
    server, bp, pool = session
    contacts = np.array([[0.05, 0.03, 0.0]])
    view = View(
        "contacts", TT, contacts, object_points=GRID, inlier_mask=GRID[:, 1] > 0.1, camera=CAMERA
    )
    fut = pool.submit(bp.contacts, view)
    pg = pw_browser.new_page(viewport={"width": 640, "height": 400})
    try:
        pg.goto(server.url(path="/projector/"))
        deadline = time.monotonic() + 30
        while True:
            pg.wait_for_timeout(500)
            img = _shot(pg, screens, "projector", check=False)
            red = np.argwhere((img[:, :, 0] > 150) & (img[:, :, 1] < 90) & (img[:, :, 2] < 90))
            black = np.median(img.reshape(-1, 3), axis=0).tolist() == [0, 0, 0]
            if (black and len(red) > 5) or time.monotonic() > deadline:
                break
        assert len(red) > 5
        _shot(pg, screens, "projector")  # not blank
        expect = ProjectorConfig.from_mapping(PROJECTOR).pixels(contacts)[0]  # (u, v)
        v, u = red.mean(axis=0)
        assert abs(u - expect[0]) < 4 and abs(v - expect[1]) < 4, (u, v, expect)
        # black background, and no grey cloud: only contacts and inliers are drawn
        assert np.median(img.reshape(-1, 3), axis=0).tolist() == [0, 0, 0]
        assert _count(img, (150, 150, 150), tol=10) == 0
        assert _count(img, INLIER) > 50
    finally:
        pg.close()
        server.participant_actions.put({"type": "action", "name": "done", "seq": bp.page["seq"]})
    assert isinstance(_wait(fut), Done)


def test_the_console_shows_the_plan_and_takes_notes_and_start(
    pw_browser, session, tmp_path, screens
):
    from study import Store, assign_orders

    server, bp, _ = session
    root = Path(__file__).parents[3]
    store = Store.create(tmp_path / "study", root / "protocols" / "chair_sanding.yaml")
    orders = assign_orders(store.protocol.condition_names, 10, design="williams", seed=0)
    store.write_plan(orders)
    store.close()
    console = SessionConsole(
        server,
        tmp_path / "study",
        "P03",
        bp,
        open_store=lambda: Store.open(tmp_path / "study", read_only=True),
        refresh_s=0.2,
    )
    console.start()
    pg = pw_browser.new_page()
    try:
        pg.goto(server.url("console"))
        pg.wait_for_function(
            "document.querySelectorAll('#plan tbody tr').length === 5", timeout=20000
        )
        rows = pg.locator("#plan tbody tr td:nth-child(2)").all_inner_texts()
        assert rows == orders["P03"]
        assert pg.inner_text("#participant") == "P03"
        pool = ThreadPoolExecutor(1)
        started = pool.submit(console.wait_start, orders["P03"][0], timeout=20)
        time.sleep(0.3)
        pg.fill("#note", "tablet glare at the window")
        pg.click("#cmd-note")
        pg.wait_for_function(
            "document.getElementById('notes').textContent.includes('glare')", timeout=10000
        )
        pg.click("#cmd-start")
        assert started.result(timeout=20) is True
        pg.wait_for_function(
            "document.getElementById('run-state').textContent === 'running'", timeout=10000
        )
        _shot(pg, screens, "console")
        assert "glare" in (tmp_path / "study" / "notes" / "P03.jsonl").read_text()
    finally:
        pg.close()
        console.stop()


def test_s3_replays_the_validated_arm_and_the_picture_moves(page, session, screens):
    import planning
    import robot
    import workpieces

    _, bp, pool = session
    wp = workpieces.get("chair")
    s = wp.sample_surface(0.01, seed=0)
    path = planning.raster_path(s.points[s.masks["seat_area"]])
    report = robot.validate(robot.build_cell(wp), path, force_n=10.0)
    arm = robot.geom_poses(report.execution, max_frames=20).position.reshape(-1, 3)
    target = 0.5 * (arm.min(axis=0) + arm.max(axis=0))
    camera = look_at_camera(
        target + np.array([0.9, -1.0, 0.5]), target, fov_deg=(69.0, 54.0), width=640
    )
    view = View(
        "plan_validate",
        TT,
        np.empty((0, 3)),
        object_points=s.points,
        path=path,
        validation=report,
        camera=camera,
    )
    fut = _show(
        page, bp, pool, bp.approve, view, until="document.body.dataset.step === 'plan_validate'"
    )
    assert bp._arm is not None and len(bp._arm) == len(report.execution)
    _scene_ready(bp.server)
    page.wait_for_timeout(5000)  # the scene faded in and rendered
    orange = (230, 128, 25)  # the arm's orange links (shaded)
    # first on its page (xdist), the scene client may still be loading the arm
    first = _drawn(page, screens, "s3_replay_a", lambda img: _count(img, orange, 60) > 500, 0)
    page.wait_for_timeout(2000)
    second = _shot(page, screens, "s3_replay_b")
    assert _count(first, orange, 60) > 500 and _count(second, orange, 60) > 500
    changed = int((np.abs(first.astype(int) - second.astype(int)).max(axis=2) > 40).sum())
    assert changed > 100, f"the S3 picture did not move ({changed} pixels changed)"
    page.click("#btn-approve")
    assert _wait(fut) is True
