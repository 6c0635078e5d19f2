"""The session runner: one participant through one condition's steps on the real task core.

A session is a state machine over the protocol's steps — intro, contacts (S1), edit (S2),
plan_validate (S3), deploy — followed by the questionnaires. The runner owns the task
(`interfaces.TaskModel`), the robot cell and the session clock; it talks to the participant
only through `interfaces.Participant`, showing what the condition allows (`interfaces.build_view`).
Every event is stored the moment it happens (`Store.log_event` commits), so a killed run loses
nothing committed. `run_study` runs every unfinished session of the plan, in plan order,
optionally in worker processes (one per participant at a time); a session interrupted earlier
restarts (the store marks the old one aborted, its events stay). Seeds come from the master
seed and names (participant, condition), never from the order of execution.
"""

from __future__ import annotations

import json
import math
import traceback
from collections.abc import Callable
from concurrent.futures import ProcessPoolExecutor, as_completed
from dataclasses import dataclass, field
from multiprocessing import get_context
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from interfaces import Condition, CropEdit, TaskConfig, TaskModel
from interfaces.participant import (
    ClearContacts,
    ContactInput,
    Done,
    Participant,
    UndoContacts,
    UndoCrop,
    View,
    build_view,
    display_camera,
)
from study.protocol import OUTCOME_MEASURES
from study.simulated import (
    SimulatedParticipant,
    SimulationParams,
    Traits,
    derive_seed,
    sample_demographics,
)
from study.store import StoreError

if TYPE_CHECKING:
    from segmentation import SegmentationResult

__all__ = [
    "OUTCOMES",
    "SIMULATION_FILE",
    "Environment",
    "RunnerError",
    "SimulatedFactory",
    "environment",
    "run_session",
    "run_study",
]

#: objective outcome measures of every session (the protocol's list: hypotheses may name them)
OUTCOMES = OUTCOME_MEASURES
#: the study directory's record of how it was simulated (master seed), read by `resume`
SIMULATION_FILE = "simulation.json"
#: a guard against a participant that never says Done
MAX_INPUTS = 200
MAX_ROUNDS = 4


class RunnerError(ValueError):
    """A study directory or plan the runner cannot run (named, with what to do)."""


@dataclass
class Environment:
    """What every session of a study in this process shares: the workpiece, the scan, the cell."""

    workpiece: Any
    target: str
    sensor: str
    points: np.ndarray
    truth: np.ndarray
    scan_seed: int
    tool: str | None = None
    cells: dict[str, Any] = field(default_factory=dict)
    cameras: dict[str, Any] = field(default_factory=dict)

    @property
    def cell(self) -> Any:
        """The robot cell (one per process; every demonstration and validation resets it)."""
        if "cell" not in self.cells:
            import robot

            self.cells["cell"] = robot.build_cell(
                self.workpiece, tool=self.tool, target=self.target, seed=0
            )
        return self.cells["cell"]

    def camera(self, condition: Condition) -> Any:
        if condition.name not in self.cameras:
            self.cameras[condition.name] = display_camera(condition, self.workpiece)
        return self.cameras[condition.name]


_ENVIRONMENTS: dict[tuple[str, str, str, int, str | None], Environment] = {}


def environment(
    workpiece: str, target: str, sensor: str, scan_seed: int, tool: str | None = None
) -> Environment:
    """The shared environment, built once per process (scan and cell are the slow parts);
    ``tool``: the finishing tool on the cell's flange (None: the workpiece's default)."""
    key = (workpiece, target, sensor, int(scan_seed), tool)
    if key not in _ENVIRONMENTS:
        import workpieces

        wp = workpieces.get(workpiece)
        if target not in wp.targets:
            raise RunnerError(
                f"workpiece {workpiece!r} has no target region {target!r}; targets: "
                f"{', '.join(wp.targets)}"
            )
        scan = wp.scan(sensor, seed=scan_seed)
        _ENVIRONMENTS[key] = Environment(
            wp, target, sensor, scan.points, scan.mask(target), int(scan_seed), tool
        )
    return _ENVIRONMENTS[key]


def _protocol_environment(protocol: Any, master_seed: int) -> Environment:
    return environment(
        protocol.workpiece,
        protocol.target or _default_target(protocol.workpiece),
        protocol.sensor,
        derive_seed(master_seed, "scan"),
        protocol.task.get("tool"),
    )


def _default_target(workpiece: str) -> str:
    import workpieces

    return str(workpieces.get(workpiece).default_target)


def _jsonable(value: Any) -> Any:
    if isinstance(value, dict):
        return {str(k): _jsonable(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [_jsonable(v) for v in value]
    if isinstance(value, np.ndarray):
        return _jsonable(value.tolist())
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, float) and not math.isfinite(value):
        return None
    return value


class _Session:
    """The state of one running session (clock, task, counters) and its event log."""

    def __init__(
        self,
        store: Any,
        session_id: int,
        env: Environment,
        condition: Condition,
        config: TaskConfig,
        participant: Participant,
        seed: int,
    ) -> None:
        self.store, self.sid, self.env = store, session_id, env
        self.condition, self.participant, self.seed = condition, participant, seed
        self.t = 0.0
        self.updates = 0
        self.failed: str | None = None
        self.message = ""
        self._views: dict[tuple[str, bool], View] = {}
        cell_ready = env.cell  # build before the clock-critical part

        def validator(path: Any) -> Any:
            import robot

            return robot.validate(cell_ready, path, force_n=config.force_n, target=env.target)

        self.task = TaskModel(env.points, config, validator=validator)
        self.task.on_change(self._changed)
        self.camera = env.camera(condition)

    def _changed(self, stage: str) -> None:
        """`TaskModel.on_change`: the shown views are stale; a new segmentation is one more
        feedback update where the condition shows every update."""
        self._views.clear()
        if stage == "segmentation" and self.condition.feedback_timing == "continuous":
            self.updates += 1

    # ------------------------------------------------------------------ bookkeeping
    def log(self, kind: str, **payload: Any) -> None:
        self.store.log_event(self.sid, kind, _jsonable(payload), round(self.t, 3))

    def tick(self) -> None:
        """Add the participant's own time since the last call to the session clock."""
        self.t += float(self.participant.think_time_s())

    def view(
        self, stage: str, *, show_result: bool = True, deployed: dict[str, float] | None = None
    ) -> View:
        """The condition's view of the task now (rebuilt only after the task changed)."""
        key = (stage, show_result)
        if deployed is not None or key not in self._views:
            self._views[key] = build_view(
                self.task,
                self.condition,
                stage,
                camera=self.camera,
                show_result=show_result,
                deployed=deployed,
                updates=self.updates,
                message=self.message,
            )
        return self._views[key]

    def fail(self, step: str, exc: BaseException) -> None:
        self.failed = step
        self.message = f"{type(exc).__name__}: {exc}"
        self._views.clear()
        frames = traceback.extract_tb(exc.__traceback__)
        where = f"{frames[-1].filename.rsplit('/', 1)[-1]}:{frames[-1].lineno}" if frames else ""
        self.log("error", step=step, error=type(exc).__name__, message=str(exc), where=where)

    # ------------------------------------------------------------------ steps
    def intro(self) -> None:
        """The introduction (the chair study's one-minute video): the participant watches."""
        self.participant.observe(self.view("intro"))
        self.tick()
        self.log("intro")

    def contacts(self) -> None:
        timing = self.condition.feedback_timing
        revealed = timing == "continuous"
        inputs = 0
        while True:
            view = self.view("contacts", show_result=revealed)
            act = self.participant.contacts(view)
            self.tick()
            if isinstance(act, Done):
                if timing == "discrete" and not revealed and inputs:
                    revealed = True
                    self.updates += 1
                    self.log("feedback_shown", inliers=self._inliers())
                    continue
                break
            if not isinstance(act, ContactInput | UndoContacts | ClearContacts):
                raise TypeError(
                    f"participant.contacts must return ContactInput, UndoContacts, "
                    f"ClearContacts or Done; got {type(act).__name__}"
                )
            inputs += 1
            if inputs > MAX_INPUTS:
                raise RuntimeError(f"more than {MAX_INPUTS} contact inputs without Done")
            if isinstance(act, ContactInput):
                self._apply_input(act, inputs)
            else:
                self._take_back(act)
            if timing == "discrete":
                revealed = False
        if len(self.task.contact_points) == 0:
            raise RuntimeError("the participant gave no contact point")

    def _apply_input(self, act: ContactInput, index: int) -> None:
        if act.source == "robot" and act.points is not None:  # recorded by a live robot
            points = act.points
            payload = {**act.meta, "recorded": len(points), "points": np.round(points, 4)}
            self.log("robot_contacts", **payload)
        elif act.source == "robot":
            import robot

            demo = robot.record_demonstration(
                self.env.cell,
                list(act.strokes),
                seed=derive_seed(self.seed, "stroke", str(index)),
            )
            self.t += float(demo.sim_time_s)
            points = demo.points
            self.log(
                "demonstration",
                strokes=len(act.strokes),
                recorded=len(points),
                sim_time_s=round(float(demo.sim_time_s), 3),
                force_mean_n=round(float(demo.forces.mean()), 3) if len(points) else 0.0,
                stroke_length_m=round(
                    sum(
                        float(np.linalg.norm(np.diff(s.waypoints, axis=0), axis=1).sum())
                        for s in act.strokes
                    ),
                    4,
                ),
            )
        else:
            assert act.points is not None
            points = act.points
            self.log("taps", source=act.source, points=np.round(points, 4), **act.meta)
        self._views.clear()  # the contact points shown changed
        if len(points) == 0:
            return
        result = self.task.add_contact_points(points)
        self._log_segmentation(result)

    def _log_segmentation(self, result: SegmentationResult | None) -> None:
        """Log the model Algorithm 1 now selects (``None``: no model yet, nothing logged)."""
        if result is not None:
            self.log(
                "segmentation",
                contacts=len(self.task.contact_points),
                model=result.model,
                inliers=int(result.object_inliers.sum()),
                score=round(float(result.score), 6),
            )

    def _take_back(self, act: UndoContacts | ClearContacts) -> None:
        """Undo the last contact input, or clear every contact point; a refusal (nothing to
        undo or clear) is logged, not raised: the participant is simply asked again."""
        kind = "undo_contacts" if isinstance(act, UndoContacts) else "clear_contacts"
        before = len(self.task.contact_points)
        try:
            if isinstance(act, UndoContacts):
                result = self.task.undo_contact_points()
            elif before:
                result = self.task.remove_contact_points(list(range(before)))
            else:
                raise ValueError("no contact points to clear")
        except ValueError as exc:  # SegmentationError: nothing to undo
            self.log(f"{kind}_refused", message=str(exc))
            return
        self._views.clear()
        self.log(
            kind,
            removed=before - len(self.task.contact_points),
            contacts=len(self.task.contact_points),
        )
        self._log_segmentation(result)

    def _inliers(self) -> int:
        if not self.task.stage_ready("segmentation"):
            return 0
        return int(self.task.segmentation.object_inliers.sum())

    def edit(self) -> None:
        surface = self.task.cropped
        self.log("surface", vertices=len(surface.vertices), area_m2=round(surface.area_m2, 5))
        for _ in range(MAX_INPUTS):
            act = self.participant.edit(self.view("edit"))
            self.tick()
            if isinstance(act, Done):
                return
            if isinstance(act, UndoCrop):
                try:
                    mesh = self.task.undo_crop()
                except ValueError as exc:  # TaskError: no crop to undo
                    self.log("undo_crop_refused", message=str(exc))
                    continue
                self._views.clear()
                self.log(
                    "undo_crop",
                    edits=len(self.task.edits),
                    vertices=len(mesh.vertices),
                    area_m2=round(mesh.area_m2, 5),
                )
                continue
            if not isinstance(act, CropEdit):
                raise TypeError(
                    f"participant.edit must return CropEdit, UndoCrop or Done; got "
                    f"{type(act).__name__}"
                )
            try:
                mesh = self.task.crop(act)
            except ValueError as exc:  # e.g. a rectangle that would remove everything
                self.log("edit_refused", message=str(exc))
                continue
            self.log(
                "edit",
                screen_rect=None if act.screen_rect is None else list(act.screen_rect),
                vertices=len(mesh.vertices),
                area_m2=round(mesh.area_m2, 5),
            )
        raise RuntimeError(f"more than {MAX_INPUTS} edits without Done")

    def plan_validate(self) -> bool:
        path = self.task.path
        self.log("path", length_m=round(path.length_m, 4), passes=path.n_passes)
        rep = self.task.validation
        self._log_validation("validation", rep)
        ok = bool(self.participant.approve(self.view("plan_validate")))
        self.tick()
        self.log("approve", approved=ok)
        return ok

    def _log_validation(self, kind: str, rep: Any) -> None:
        """Every scalar of the report (so why a validation failed is in the store)."""
        d = rep.to_dict()
        scalars: dict[str, Any] = {
            k: (round(v, 6) if isinstance(v, float) else v)
            for k, v in d.items()
            if isinstance(v, bool | int | float | str) and "wall_time" not in k
        }
        for key in ("failed_checks", "failure_reasons"):  # why it failed, and where
            scalars[key] = list(d.get(key) or ())
        self.log(kind, **scalars)

    def deploy(self) -> dict[str, float]:
        rep = self.task.validation  # the deployed run is the simulated execution
        d = rep.to_dict()
        deployed = {
            "ran": 1.0,
            "ok": float(bool(d.get("ok"))),
            "coverage": float(d.get("coverage", 0.0)),
            "off_target_area_m2": float(d.get("off_target_area_m2", 0.0)),
        }
        self._log_validation("deploy", rep)
        return deployed


def _config(protocol: Any, seed: int) -> TaskConfig:
    return protocol.task_config(seed)


def run_session(
    store: Any,
    participant_id: str,
    condition: Condition,
    participant: Participant,
    *,
    seed: int,
    env: Environment | None = None,
) -> dict[str, float]:
    """Run one session to the end and store it; returns its objective outcomes.

    A failure of the task core (no model fits, the planner or the cell refuses) is stored as
    an ``error`` event, the remaining pipeline steps are skipped, the participant still answers
    the questionnaires, and the outcomes say so (``validation_ok`` 0). The study goes on.
    """
    protocol = store.protocol
    env = env or _protocol_environment(protocol, 0)
    config = _config(protocol, derive_seed(seed, "task") % (2**31))
    sid = store.start_session(participant_id, condition.name)
    s = _Session(store, sid, env, condition, config, participant, seed)
    s.log("session_start", condition=condition.name, seed=str(seed), steps=list(protocol.steps))
    steps = list(protocol.steps)
    edit_allowed = condition.edit_and_validate and "edit" in steps
    validate_allowed = condition.edit_and_validate and "plan_validate" in steps
    deployed: dict[str, float] | None = None
    for step in steps:
        if s.failed:
            s.log("step_skipped", step=step, reason=f"the {s.failed} step failed")
            continue
        s.log("step", step=step)
        try:
            if step == "intro":
                s.intro()
            elif step == "contacts":
                s.contacts()
            elif step == "edit":
                if edit_allowed:
                    s.edit()
                else:
                    s.log("step_skipped", step=step, reason="the condition allows no editing")
            elif step == "plan_validate":
                if not validate_allowed:
                    s.log("step_skipped", step=step, reason="the condition shows no validation")
                    continue
                for _round in range(MAX_ROUNDS):
                    if s.plan_validate():
                        break
                    if not edit_allowed or _round == MAX_ROUNDS - 1:
                        break
                    s.log("retry", round=_round + 1)
                    s.edit()
            elif step == "deploy":
                deployed = s.deploy()
        except StoreError:
            raise  # the store cannot write: nothing to record it in, stop here
        except Exception as exc:  # the task core failed: record it, do not hide it
            s.fail(step, exc)
    final = s.view("deploy", deployed=deployed)
    participant.observe(final)
    s.tick()
    t_task = s.t
    outcomes = _outcomes(s, t_task)
    for q in protocol.questionnaires.after_each:
        from analysis.questionnaires import builtin_registry

        items = builtin_registry().get(q).items
        answers = participant.answer(q, items)
        s.tick()
        store.add_responses(sid, q, answers)
        s.log("questionnaire", name=q)
    store.add_outcomes(sid, outcomes)
    s.log("session_end", **outcomes)
    store.finish_session(sid)
    return outcomes


def _outcomes(s: _Session, t_task: float) -> dict[str, float]:
    task, env = s.task, s.env
    iou = 0.0
    if task.stage_ready("segmentation"):
        inl = task.segmentation.object_inliers
        if task.stage_ready("cropped") and task.edits:
            inl = inl & (task.cropped.distance(env.points) <= task.config.tau)
        union = int((inl | env.truth).sum())
        iou = float((inl & env.truth).sum() / union) if union else 0.0
    coverage, off, ok = 0.0, 0.0, 0.0
    if task.stage_ready("validation") and not s.failed:
        d = task.validation.to_dict()
        coverage = float(d.get("coverage", 0.0))
        off = float(d.get("off_target_area_m2", 0.0))
        ok = float(bool(d.get("ok")))
    return {
        "time_on_task_s": round(t_task, 3),
        "contact_points": float(len(task.contact_points)),
        "iou": round(iou, 6),
        "coverage": round(coverage, 6),
        "off_target_area_m2": round(off, 8),
        "validation_ok": ok,
    }


# ---------------------------------------------------------------------- study level
MakeParticipant = Callable[[str, Condition, int, int, Any], Participant]


@dataclass(frozen=True)
class SimulatedFactory:
    """Builds the simulated participant of a session (picklable, for worker processes)."""

    master_seed: int = 0

    def __call__(
        self, participant_id: str, condition: Condition, position: int, seed: int, protocol: Any
    ) -> Participant:
        params = SimulationParams.from_mapping(protocol.simulation)
        traits = Traits.sample(params, derive_seed(self.master_seed, participant_id))
        env = _protocol_environment(protocol, self.master_seed)
        return SimulatedParticipant(
            workpiece=env.workpiece,
            target=env.target,
            condition=condition,
            params=params,
            traits=traits,
            seed=derive_seed(seed, "participant"),
            position=position,
            tau=protocol.task_config(seed).tau,
        )


def read_simulation(study_dir: Path) -> dict[str, Any]:
    path = Path(study_dir) / SIMULATION_FILE
    if not path.exists():
        return {}
    try:
        data = json.loads(path.read_text())
    except json.JSONDecodeError as exc:
        raise RunnerError(f"{path} is not valid JSON ({exc}); it holds the master seed") from None
    if not isinstance(data, dict) or not isinstance(data.get("seed"), int):
        raise RunnerError(f"{path} must hold an object with an integer 'seed'; got {data!r}")
    return data


def write_simulation(study_dir: Path, *, seed: int, participants: int) -> None:
    path = Path(study_dir) / SIMULATION_FILE
    tmp = path.with_suffix(".tmp")
    text = json.dumps({"seed": int(seed), "participants": int(participants), "simulated": True})
    tmp.write_text(text + "\n")
    tmp.replace(path)


def add_simulated_participants(store: Any, orders: dict[str, list[str]], seed: int) -> None:
    """Register the plan's participants as simulated, with sampled demographics."""
    for pid in orders:
        store.add_participant(
            pid, simulated=True, demographics=sample_demographics(derive_seed(seed, pid, "demo"))
        )


def _todo(store: Any) -> dict[str, list[tuple[int, str]]]:
    """Per participant (plan order): the (position, condition) pairs not yet done."""
    plan = store.plan()
    if plan.empty:
        raise RunnerError(
            f"the study at {store.path if hasattr(store, 'path') else '?'} has no plan; "
            "write one first (surfstudy plan / simulate)"
        )
    sessions = store.sessions()
    done = set()
    if not sessions.empty:
        d = sessions[sessions["state"] == "done"]
        done = set(zip(d["participant"], d["condition"], strict=True))
    todo: dict[str, list[tuple[int, str]]] = {}
    for row in plan.sort_values(["participant", "position"], kind="stable").itertuples():
        if (row.participant, row.condition) not in done:
            todo.setdefault(str(row.participant), []).append(
                (int(row.position), str(row.condition))
            )
    order = list(dict.fromkeys(str(p) for p in plan["participant"]))
    return {p: todo[p] for p in order if p in todo}


def _final_todo(store: Any) -> list[str]:
    """Participants (plan order) who finished every planned condition but not yet every one of
    the protocol's final questionnaires."""
    final = tuple(store.protocol.questionnaires.final)
    if not final:
        return []
    plan, sessions = store.plan(), store.sessions()
    done = sessions.loc[sessions["state"] == "done"]
    done_pairs = set(zip(done["participant"], done["condition"], strict=True))
    answered = store.final_responses_table()
    have = set(zip(answered["participant"], answered["questionnaire"], strict=True))
    out = []
    for pid, rows in plan.groupby("participant", sort=False):
        finished = all((pid, c) in done_pairs for c in rows["condition"])
        if finished and any((pid, q) not in have for q in final):
            out.append(str(pid))
    return out


def ask_final(
    store: Any, participant_id: str, make_participant: MakeParticipant, seed: int
) -> list[str]:
    """Ask the protocol's final questionnaires (``questionnaires.final``) not yet answered by
    `participant_id`, once, after all conditions; returns the names asked. The participant is
    built for the last condition of their order with a seed of its own (master seed,
    participant, "final"), so a resumed study answers as an uninterrupted one."""
    from analysis.questionnaires import builtin_registry

    protocol = store.protocol
    answered = store.final_responses_table()
    have = set(answered.loc[answered["participant"] == participant_id, "questionnaire"])
    todo = [q for q in protocol.questionnaires.final if q not in have]
    if not todo:
        return []
    plan = store.plan()
    mine = plan.loc[plan["participant"] == participant_id].sort_values("position")
    if mine.empty:
        raise RunnerError(f"participant {participant_id!r} is not in the plan")
    last = mine.iloc[-1]
    condition = _conditions(protocol)[str(last["condition"])]
    participant = make_participant(
        participant_id,
        condition,
        int(last["position"]),
        derive_seed(seed, participant_id, "final"),
        protocol,
    )
    registry = builtin_registry()
    for q in todo:
        store.add_final_responses(participant_id, q, participant.answer(q, registry.get(q).items))
    return todo


def _conditions(protocol: Any) -> dict[str, Condition]:
    return {c.name: c for c in protocol.conditions}


def run_participant(
    study_dir: str | Path, participant_id: str, make_participant: MakeParticipant, seed: int
) -> int:
    """Run the participant's unfinished sessions in plan order, then (all done) the final
    questionnaires they have not answered (`ask_final`); returns how many sessions ran."""
    from study.store import Store

    store = Store.open(study_dir)
    try:
        protocol = store.protocol
        conditions = _conditions(protocol)
        env = _protocol_environment(protocol, seed)
        todo = _todo(store).get(participant_id, [])
        for position, name in todo:
            session_seed = derive_seed(seed, participant_id, name)
            participant = make_participant(
                participant_id, conditions[name], position, session_seed, protocol
            )
            run_session(
                store, participant_id, conditions[name], participant, seed=session_seed, env=env
            )
        if participant_id in _final_todo(store):
            ask_final(store, participant_id, make_participant, seed)
        return len(todo)
    finally:
        close = getattr(store, "close", None)
        if close is not None:
            close()


def run_study(
    study_dir: str | Path,
    *,
    make_participant: MakeParticipant | None = None,
    workers: int = 1,
    progress: bool = True,
    seed: int | None = None,
) -> dict[str, int]:
    """Run every unfinished session of the study's plan; returns sessions run per participant.

    ``seed``: the master seed (default: the one recorded in ``simulation.json``, else 0).
    ``workers`` > 1 runs participants in that many processes, each with its own store
    connection; the results do not depend on it.
    """
    from study.store import Store

    if not isinstance(workers, int) or isinstance(workers, bool) or workers < 1:
        raise RunnerError(f"workers must be an integer >= 1; got {workers!r}")
    study_dir = Path(study_dir)
    master = seed if seed is not None else int(read_simulation(study_dir).get("seed", 0))
    factory = make_participant or SimulatedFactory(master)
    store = Store.open(study_dir)
    try:
        todo = _todo(store)
        for pid in _final_todo(store):  # every session done, final questionnaires missing
            todo.setdefault(pid, [])
        order = list(dict.fromkeys(str(p) for p in store.plan()["participant"]))
        todo = {p: todo[p] for p in order if p in todo}
    finally:
        close = getattr(store, "close", None)
        if close is not None:
            close()
    total = sum(len(v) for v in todo.values())
    bar = _progress(total, progress)
    ran: dict[str, int] = {}
    try:
        if workers == 1 or len(todo) <= 1:
            for pid in todo:
                ran[pid] = run_participant(study_dir, pid, factory, master)
                bar.update(ran[pid])
        else:
            ctx = get_context("spawn")
            with ProcessPoolExecutor(max_workers=workers, mp_context=ctx) as pool:
                futures = {
                    pool.submit(run_participant, study_dir, pid, factory, master): pid
                    for pid in todo
                }
                for fut in as_completed(futures):
                    ran[futures[fut]] = fut.result()
                    bar.update(ran[futures[fut]])
    finally:
        bar.close()
    return {pid: ran[pid] for pid in todo if pid in ran}


class _NoBar:
    def update(self, n: int) -> None:
        pass

    def close(self) -> None:
        pass


def _progress(total: int, enabled: bool) -> Any:
    if not enabled:
        return _NoBar()
    from tqdm import tqdm

    return tqdm(total=total, unit="session", desc="sessions")


def summarize(study_dir: str | Path) -> str:
    """A few lines on a study directory: sessions by state, task-core errors, outcome means."""
    from study.store import Store

    store = Store.open(study_dir, read_only=True)
    try:
        sessions = store.sessions()
        events = store.events()
        outcomes = store.outcomes_table()
        people = store.participants()
    finally:
        store.close()
    states = sessions["state"].value_counts().to_dict() if not sessions.empty else {}
    lines = [
        f"{study_dir}: {len(people)} participants, sessions "
        + ", ".join(f"{k} {v}" for k, v in sorted(states.items()))
    ]
    errors = events[events["type"] == "error"] if not events.empty else events
    if len(errors):
        lines.append(
            f"task-core errors in {errors['session_id'].nunique()} sessions (events 'error')"
        )
    if not outcomes.empty:
        means = outcomes.pivot_table(index="condition", columns="measure", values="value")
        cols = [c for c in OUTCOMES if c in means.columns]
        lines.append(means[cols].round(3).to_string())
    if len(people) and people["simulated"].astype(bool).all():
        lines.append(
            "SIMULATED participants: these data are for piloting and power planning, not evidence."
        )
    return "\n".join(lines)
