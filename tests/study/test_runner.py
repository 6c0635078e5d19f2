"""The session runner on the real task core: every condition end to end, what each condition
lets the participant see, kill -9 then resume, and 1 vs 2 workers.

Sessions run on a small study (the chair scanned by the HMD's sparse spatial map, ~1200
points, Poisson depth 6) so that one session takes about a second.
"""

from __future__ import annotations

import os
import signal
import sqlite3
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

import interfaces
from interfaces import CONDITIONS, TaskConfig, TaskModel, build_view, get_condition
from interfaces.participant import ContactInput, Done, look_at_camera
from study import Store, export_study
from study.commands.simulate import prepare
from study.runner import OUTCOMES, RunnerError, run_study

ROOT = Path(__file__).resolve().parents[2]

PROTOCOL = """\
kind: study
title: Small simulated chair study (tests)
workpiece: chair
target: seat_area
sensor: hmd
task:
  tau: {tau}
  iterations_per_update: 10
  poisson_depth: 6
conditions: [{conditions}]
counterbalancing:
  design: {design}
  seed: 0
steps: [intro, contacts, edit, plan_validate, deploy]
questionnaires:
  after_each: [understanding, tlx, quesi]
analysis:
  alpha: 0.05
participants: {n}
simulation:
  behaviour:
    max_taps: 10
    max_strokes: 5
"""


def write_protocol(
    path: Path,
    *,
    conditions: list[str],
    n: int = 1,
    tau: float = 0.02,
    design: str = "latin",
) -> Path:
    path.write_text(PROTOCOL.format(conditions=", ".join(conditions), n=n, tau=tau, design=design))
    return path


def make_study(tmp: Path, name: str, **kwargs) -> Path:
    proto = write_protocol(tmp / f"{name}.yaml", **kwargs)
    return prepare(None, str(proto), str(tmp / name), kwargs.get("n", 1), 7)


def exports(study_dir: Path, out: Path) -> dict[str, bytes]:
    """Every file `surfstudy export` writes, by relative path."""
    with Store.open(study_dir, read_only=True) as store:
        export_study(store, out)
    return {str(p.relative_to(out)): p.read_bytes() for p in sorted(out.rglob("*")) if p.is_file()}


# ----------------------------------------------------------------------------- every condition
@pytest.fixture(scope="module")
def all_conditions(tmp_path_factory: pytest.TempPathFactory) -> Path:
    tmp = tmp_path_factory.mktemp("all")
    study_dir = make_study(tmp, "all", conditions=sorted(CONDITIONS), design="random")
    run_study(study_dir, progress=False)
    return study_dir


def test_every_registered_condition_runs_end_to_end(all_conditions: Path) -> None:
    with Store.open(all_conditions, read_only=True) as store:
        sessions = store.sessions()
        events = store.events()
        outcomes = store.outcomes_table()
        responses = store.responses_table()
        people = store.participants()
    assert sorted(sessions["condition"]) == sorted(CONDITIONS)
    assert (sessions["state"] == "done").all()
    assert bool(people["simulated"].all())
    for name in CONDITIONS:
        cond = get_condition(name)
        ev = events[events["condition"] == name]
        types = list(ev["type"])
        out = outcomes[outcomes["condition"] == name].set_index("measure")["value"]
        assert sorted(out.index) == sorted(OUTCOMES), name
        assert out["time_on_task_s"] > 60  # at least the introduction
        assert out["contact_points"] >= 1
        # a failure of the task core is recorded, never hidden: error event xor a deployment
        failed = "error" in types
        assert failed != ("deploy" in types), (name, types)
        if failed:
            assert out["validation_ok"] == 0
        if cond.input_device == "robot":
            demos = [p for p, t in zip(ev["payload"], types, strict=True) if t == "demonstration"]
            assert demos and all(d["recorded"] > 0 for d in demos), name
            assert "taps" not in types
        else:
            assert "taps" in types and "demonstration" not in types
        assert ("feedback_shown" in types) == (cond.feedback_timing == "discrete"), name
        if not cond.edit_and_validate:
            assert "edit" not in types and "approve" not in types
        r = responses[responses["condition"] == name]
        assert set(r["questionnaire"]) == {"understanding", "tlx", "quesi"}
        assert len(r) == 5 + 6 + 14
        tlx = r[r["questionnaire"] == "tlx"]["value"]
        assert ((tlx % 5) == 0).all() and tlx.between(0, 100).all()
        assert r[r["questionnaire"] != "tlx"]["value"].between(1, 5).all()


def test_event_times_run_forward_and_steps_in_protocol_order(all_conditions: Path) -> None:
    with Store.open(all_conditions, read_only=True) as store:
        events = store.events()
    for _, ev in events.groupby("session_id"):
        assert np.all(np.diff(ev["t"].to_numpy()) >= 0)
        steps = [p["step"] for p, t in zip(ev["payload"], ev["type"], strict=True) if t == "step"]
        order = ["intro", "contacts", "edit", "plan_validate", "deploy"]
        assert steps == [s for s in order if s in steps]


# ----------------------------------------------------------------------------- the view
@pytest.fixture(scope="module")
def plane_task() -> TaskModel:
    rng = np.random.default_rng(0)
    xy = rng.uniform(-0.2, 0.2, (3000, 2))
    pts = np.column_stack([xy, 0.001 * rng.normal(size=3000)])
    task = TaskModel(pts, TaskConfig(iterations_per_update=5, poisson_depth=6))
    task.add_contact_points(pts[:6])
    return task


def test_view_shows_only_what_the_condition_allows(plane_task: TaskModel) -> None:
    rx = build_view(plane_task, get_condition("R-X"), "contacts")
    assert rx.object_points is None and rx.inlier_mask is None and rx.model is None
    rhd = get_condition("R-H/D")
    assert build_view(plane_task, rhd, "contacts", show_result=False).inlier_mask is None
    shown = build_view(plane_task, rhd, "contacts", show_result=True)
    assert shown.inlier_mask is not None and shown.inlier_mask.sum() > 2000
    assert shown.model is None  # no overlay in R-H/D
    rhm = build_view(plane_task, get_condition("R-H/M"), "contacts")
    assert rhm.model == "plane" and rhm.model_params is not None
    assert build_view(plane_task, get_condition("R-H"), "contacts").model is None
    # the surface only in S2 and only where editing is part of the condition
    plane_task.surface  # noqa: B018 - compute the stage
    assert build_view(plane_task, get_condition("T-T"), "edit").surface is not None
    assert build_view(plane_task, get_condition("T-T"), "contacts").surface is None
    assert build_view(plane_task, get_condition("R-X"), "edit").surface is None
    with pytest.raises(interfaces.TaskError, match="unknown stage 'S4'"):
        build_view(plane_task, rhd, "S4")


def test_look_at_camera_matches_the_field_of_view() -> None:
    cam = look_at_camera((0, -1, 1), (0, 0, 1), fov_deg=(43.0, 29.0), width=860)
    uv, depth = cam.project(np.array([[0.0, 0.0, 1.0]]))
    assert np.allclose(uv[0], [430, cam.height / 2]) and np.isclose(depth[0], 1.0)
    # a point 21.5 deg to the right lies on the right image border; 14.5 deg up on the top
    right = np.tan(np.radians(21.5))
    up = np.tan(np.radians(14.5))
    uv, _ = cam.project(np.array([[right, 0.0, 1.0], [0.0, 0.0, 1.0 + up]]))
    assert np.isclose(uv[0, 0], 860, atol=0.5)
    assert np.isclose(uv[1, 1], 0.0, atol=1.0)


def test_contact_input_refuses_bad_input() -> None:
    with pytest.raises(interfaces.TaskError, match="source must be 'robot', 'tablet' or 'hmd'"):
        ContactInput("mouse", points=np.zeros((1, 3)))  # type: ignore[arg-type]
    with pytest.raises(interfaces.TaskError, match="robot ContactInput needs either strokes"):
        ContactInput("robot")  # live recorded points are accepted (test_runner_undo.py)
    with pytest.raises(interfaces.TaskError, match="tablet ContactInput needs points"):
        ContactInput("tablet")
    with pytest.raises(
        interfaces.TaskError,
        match=r"^ContactInput points must be finite; got 3 non-finite values \(first at row 0\)$",
    ):
        ContactInput("tablet", points=np.full((1, 3), np.nan))
    assert isinstance(Done(), Done)


def test_run_study_refuses_bad_workers_and_a_missing_plan(tmp_path: Path) -> None:
    proto = write_protocol(tmp_path / "p.yaml", conditions=["T-T", "H-H"])
    Store.create(tmp_path / "s", proto).close()
    with pytest.raises(RunnerError, match="workers must be an integer >= 1; got 0"):
        run_study(tmp_path / "s", workers=0, progress=False)
    with pytest.raises(RunnerError, match="has no plan"):
        run_study(tmp_path / "s", progress=False)


# ----------------------------------------------------------------------------- resume, workers
@pytest.fixture(scope="module")
def reference(tmp_path_factory: pytest.TempPathFactory) -> Path:
    tmp = tmp_path_factory.mktemp("ref")
    study_dir = make_study(tmp, "ref", conditions=["T-T", "H-H"], n=2)
    run_study(study_dir, progress=False, workers=1)
    return study_dir


def _assert_same(a: Path, b: Path, tmp: Path) -> None:
    """Byte-identical exports (tidy CSVs, wide, events, Psych-DS) of two study directories."""
    ea, eb = exports(a, tmp / "export_a"), exports(b, tmp / "export_b")
    assert sorted(ea) == sorted(eb)
    assert len(ea) >= 6 and "events.jsonl" in ea and len(ea["events.jsonl"]) > 1000
    for name in ea:
        assert ea[name] == eb[name], f"{name} differs"


@pytest.mark.slow
def test_two_workers_give_the_same_study(reference: Path, tmp_path: Path) -> None:
    study_dir = make_study(tmp_path, "ref", conditions=["T-T", "H-H"], n=2)
    run_study(study_dir, progress=False, workers=2)
    _assert_same(reference, study_dir, tmp_path)


def _wait_for_running_session(db: Path, proc: subprocess.Popen, timeout: float = 120) -> None:
    """Until the second session has logged a few events (the first one is done)."""
    t0 = time.monotonic()
    while time.monotonic() - t0 < timeout:
        if proc.poll() is not None:
            pytest.fail(f"the simulation ended before it was killed: {proc.returncode}")
        try:
            with sqlite3.connect(f"file:{db}?mode=ro", uri=True, timeout=5) as conn:
                done = conn.execute("SELECT COUNT(*) FROM sessions WHERE state='done'").fetchone()
                events = conn.execute(
                    "SELECT COUNT(*) FROM events e JOIN sessions s USING (session_id) "
                    "WHERE s.state = 'running'"
                ).fetchone()
            if done[0] >= 1 and events[0] >= 4:
                return
        except sqlite3.Error:
            pass
        time.sleep(0.05)
    pytest.fail("no second session started in time")


@pytest.mark.slow
def test_kill_9_then_resume_equals_an_uninterrupted_run(reference: Path, tmp_path: Path) -> None:
    proto = write_protocol(tmp_path / "ref.yaml", conditions=["T-T", "H-H"], n=2)
    study_dir = tmp_path / "ref"
    env = {**os.environ, "PYTHONPATH": str(ROOT), "MUJOCO_GL": "egl"}
    cmd = [sys.executable, "-m", "study.cli", "simulate", "--protocol", str(proto)]
    cmd += ["--out", str(study_dir), "--participants", "2", "--seed", "7", "--quiet"]
    proc = subprocess.Popen(cmd, env=env, cwd=ROOT, stdout=subprocess.DEVNULL)
    try:
        _wait_for_running_session(study_dir / "study.sqlite", proc)
    finally:
        proc.send_signal(signal.SIGKILL)
        proc.wait()
    with Store.open(study_dir, read_only=True) as store:
        before = store.sessions()
    assert (before["state"] == "running").sum() == 1  # killed inside a session
    done_before = int((before["state"] == "done").sum())
    assert 1 <= done_before < 4

    resume = [sys.executable, "-m", "study.cli", "resume", str(study_dir), "--quiet"]
    res = subprocess.run(resume, env=env, cwd=ROOT, capture_output=True, text=True, check=False)
    assert res.returncode == 0, res.stderr
    with Store.open(study_dir, read_only=True) as store:
        after = store.sessions()
        events = store.events()
    assert (after["state"] == "done").sum() == 4
    aborted = after[after["state"] == "aborted"]
    assert len(aborted) == 1  # the interrupted session, its partial events kept
    assert (events["session_id"] == aborted["session_id"].iloc[0]).sum() >= 4
    _assert_same(reference, study_dir, tmp_path)


def test_resume_refuses_a_study_that_was_not_simulated(tmp_path: Path) -> None:
    from study.cli import main

    proto = write_protocol(tmp_path / "p.yaml", conditions=["T-T", "H-H"])
    Store.create(tmp_path / "s", proto).close()
    assert main(["resume", str(tmp_path / "s")]) == 2


# ----------------------------------------------------------------------------- the commands
@pytest.mark.parametrize(
    ("argv", "message"),
    [
        ([], "give either a study directory DIR or --protocol FILE --out DIR"),
        (["--protocol", "{proto}"], "--protocol FILE needs --out DIR"),
        (["{study}", "--out", "x"], "--out is for a new study"),
        (["{study}", "--protocol", "{proto}"], "give either a study directory DIR or"),
        (["--protocol", "{proto}", "--out", "{new}", "--participants", "0"], "must be >= 1"),
        (["{study}", "--participants", "3"], "has a plan for 2 participants"),
        (["{study}", "--seed", "8"], "was simulated with seed 7"),
        (["{study}", "--workers", "0"], "workers must be an integer >= 1; got 0"),
    ],
)
def test_simulate_refuses_bad_arguments(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], argv: list[str], message: str
) -> None:
    from study.cli import main

    proto = write_protocol(tmp_path / "p.yaml", conditions=["T-T", "H-H"], n=2)
    study_dir = prepare(None, str(proto), str(tmp_path / "s"), 2, 7)
    subs = {"{proto}": str(proto), "{study}": str(study_dir), "{new}": str(tmp_path / "new")}
    args = [subs.get(a, a) for a in argv]
    if "--seed" not in args and args[:1] == [str(study_dir)]:
        args += ["--seed", "7"]
    assert main(["simulate", *args, "--quiet"]) == 2
    assert message in capsys.readouterr().err
    with Store.open(study_dir, read_only=True) as store:
        assert store.sessions()["state"].eq("planned").all()  # nothing ran


def test_simulate_completes_a_study_made_by_init(tmp_path: Path) -> None:
    from study.cli import main

    proto = write_protocol(tmp_path / "p.yaml", conditions=["T-T", "H-H"], n=1)
    assert main(["init", str(tmp_path / "s"), "--protocol", str(proto)]) == 0
    assert main(["simulate", str(tmp_path / "s"), "--quiet"]) == 0
    with Store.open(tmp_path / "s", read_only=True) as store:
        assert store.sessions()["state"].eq("done").sum() == 2
        assert bool(store.participants()["simulated"].all())
    assert main(["resume", str(tmp_path / "s"), "--quiet"]) == 0  # nothing left: a no-op


class _Stubborn:
    """A participant who taps the same point twice: no shape primitive can be fitted."""

    def __init__(self) -> None:
        self.taps = 0

    def contacts(self, view: interfaces.View) -> ContactInput | Done:
        self.taps += 1
        if self.taps > 2:
            return Done()
        return ContactInput("tablet", points=np.array([[0.1, 0.0, 0.21]]))

    def edit(self, view: interfaces.View) -> Done:
        return Done()

    def approve(self, view: interfaces.View) -> bool:
        return True

    def answer(self, questionnaire: str, items: list[str]) -> dict[str, float]:
        return dict.fromkeys(items, 3.0 if questionnaire != "tlx" else 50.0)

    def observe(self, view: interfaces.View) -> None:
        self.seen = view

    def think_time_s(self) -> float:
        return 1.0


def test_a_failing_task_core_is_recorded_and_the_study_goes_on(tmp_path: Path) -> None:
    study_dir = make_study(tmp_path, "s", conditions=["T-T", "H-H"], n=1)

    def factory(pid: str, condition: object, position: int, seed: int, protocol: object):
        return _Stubborn()

    ran = run_study(study_dir, make_participant=factory, progress=False)
    assert ran == {"P01": 2}
    with Store.open(study_dir, read_only=True) as store:
        sessions = store.sessions()
        events = store.events()
        outcomes = store.outcomes_table()
    assert sessions["state"].eq("done").all() and len(sessions) == 2
    errors = events[events["type"] == "error"]
    assert len(errors) == 2
    assert all("no shape primitive fits" in p["message"] for p in errors["payload"])
    assert set(p["step"] for p in errors["payload"]) == {"edit"}
    skipped = events[events["type"] == "step_skipped"]
    assert {p["step"] for p in skipped["payload"]} == {"plan_validate", "deploy"}
    ok = outcomes[outcomes["measure"] == "validation_ok"]["value"]
    assert (ok == 0).all()
    # the participant's own clock: 1 s per call
    t = outcomes[outcomes["measure"] == "time_on_task_s"]["value"]
    assert (t > 3).all() and (t < 20).all()


def test_the_simulated_participant_implements_the_interface() -> None:
    import workpieces
    from study.simulated import SimulatedParticipant, SimulationParams, Traits

    p = SimulatedParticipant(
        workpiece=workpieces.get("chair"),
        target="seat_area",
        condition=get_condition("T-T"),
        params=SimulationParams(),
        traits=Traits.sample(SimulationParams(), 0),
        seed=0,
    )
    assert isinstance(p, interfaces.Participant)
    assert not isinstance(object(), interfaces.Participant)
