"""After a failed validation the simulated participant crops where the replay showed the tool
on a protector, and keeps at it as a careful participant does (issue 7, the box study).

In the 10-participant box study four editable sessions deployed a path that touched a
protector: the replay showed the sander's body against the protector (a ``robot_environment``
contact), the participant boxed only the spots where the pad touched, cropped a rim all round
instead, retried once and then deployed the failing path.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np
import pytest

import robot
import workpieces
from interfaces import TaskConfig, TaskModel, build_view, get_condition
from interfaces.participant import Done, display_camera
from study.simulated import SimulatedParticipant, SimulationParams, Traits

TAU = 0.02  # the box protocol's
#: the inner corner of protector_0 (x 0.70-0.80, y 0.125-0.225, top at z 0.45), where the
#: study's replays showed the sander against it (P06 R-H, P08 R-H/D, P10 H-H)
CORNER = (0.70, 0.125, 0.448)


@dataclass(frozen=True)
class _Report:
    """What the S3 view shows of a validation: its verdict and where the tool touched."""

    ok: bool
    collisions: tuple[robot.Collision, ...] = ()


def _sander_on(position: tuple[float, float, float], what: str) -> robot.Collision:
    return robot.Collision("robot_environment", 12.0, 40, position, what)


@pytest.fixture(scope="module")
def cropped() -> tuple[workpieces.Workpiece, TaskModel]:
    """The box study's HMD scan, segmented, after a participant's S2 crop."""
    wp = workpieces.get("box")
    scan = wp.scan("hmd", seed=3)
    task = TaskModel(scan.points, TaskConfig(seed=0, tau=TAU, iterations_per_update=200))
    task.add_contact_points(wp.sample_contacts("top", 8, seed=0))
    assert _edit_round(_person(wp), task) >= 1
    return wp, task


def _person(wp: workpieces.Workpiece) -> SimulatedParticipant:
    params = SimulationParams.from_mapping({"behaviour": {"max_edits": 40}})
    return SimulatedParticipant(
        workpiece=wp,
        target="top",
        condition=get_condition("R-H"),
        params=params,
        traits=Traits.sample(params, 0),
        seed=0,
        tau=TAU,
    )


def _edit_round(person: SimulatedParticipant, task: TaskModel) -> int:
    """Edits until the person is done (as the runner's S2); returns how many."""
    assert len(task.cropped.vertices)  # the surface shows once computed (as the runner's S2)
    condition = person.condition
    camera = display_camera(condition, person.wp)
    edits = 0
    while not isinstance(
        act := person.edit(build_view(task, condition, "edit", camera=camera)), Done
    ):
        task.crop(act)
        edits += 1
    return edits


def _retry_round(wp: workpieces.Workpiece, task: TaskModel, report: _Report) -> np.ndarray:
    """The surface's vertices after a participant who sees ``report`` in S3 edits again
    (the task's crops of this round are undone afterwards)."""
    person = _person(wp)
    view = build_view(task, person.condition, "plan_validate")
    assert person.approve(replace(view, validation=report)) is False  # retries
    edits = _edit_round(person, task)
    after = np.array(task.cropped.vertices)
    for _ in range(edits):
        task.undo_crop()
    return after


def test_the_sander_against_a_protector_in_the_replay_is_cropped_there(cropped) -> None:
    wp, base = cropped
    before = base.cropped.vertices
    near = np.linalg.norm(before - np.array(CORNER), axis=1) <= 0.06
    assert near.sum() > 20  # the crop left surface beside the corner: the sander met it there
    after = _retry_round(
        wp, base, _Report(False, (_sander_on(CORNER, "sander_geom–wp_1_protector_0"),))
    )
    left = np.linalg.norm(after - np.array(CORNER), axis=1) <= 0.06
    # the person boxed the surface around the spot (before the fix: none of it went)
    assert left.sum() < 0.2 * near.sum(), (left.sum(), near.sum())


def _removed(before: np.ndarray, after: np.ndarray) -> np.ndarray:
    """The vertices of ``before`` a crop removed (a crop keeps the others as they are)."""
    kept = {tuple(v) for v in np.round(after, 9)}
    return before[[tuple(v) not in kept for v in np.round(before, 9)]]


def test_a_spot_in_the_replay_is_cropped_there_not_as_a_rim_all_round(cropped) -> None:
    # The study's retry rounds cut a rim 15 px inside the top's edges in the HMD view (0.60 ->
    # 0.51 m² of surface in P06 R-H) although the replay had shown where to crop.
    wp, base = cropped
    before = np.array(base.cropped.vertices)
    spot = _removed(
        before,
        _retry_round(
            wp, base, _Report(False, (_sander_on(CORNER, "sander_geom–wp_1_protector_0"),))
        ),
    )
    blind = _removed(before, _retry_round(wp, base, _Report(False)))  # failed, shown nowhere
    on_top = lambda v: v[wp.region_mask(v, "top", tol_m=TAU)]  # noqa: E731
    assert len(on_top(spot)) > 0 and len(on_top(blind)) > 0
    # with a spot, the top is cropped beside it only (within 2 pad radii and the rectangle's
    # imprecision); without one, a rim all round: far from that corner too
    dist = lambda v: np.linalg.norm(on_top(v)[:, :2] - np.array(CORNER[:2]), axis=1)  # noqa: E731
    assert dist(spot).max() < 0.15, dist(spot).max()
    assert dist(blind).max() > 0.5, dist(blind).max()


def test_the_table_or_the_body_in_the_replay_is_not_a_protector_spot(cropped) -> None:
    # only a contact on an excluded region is a spot: the sander on the table far from the
    # box, or on the top's middle, are not where a protector is
    wp, base = cropped
    far = (_sander_on((0.0, -0.6, 0.0), "link6_geom–table"), _sander_on((0.0, 0.0, 0.43), "x"))
    person = _person(wp)
    view = build_view(base, person.condition, "plan_validate")
    person.approve(replace(view, validation=_Report(False, far)))
    assert person._touched == []
    person = _person(wp)
    person.approve(replace(view, validation=_Report(False, (_sander_on(CORNER, "s–p"),))))
    assert len(person._touched) == 1


def test_a_careful_participant_retries_three_times_before_deploying_a_failed_path() -> None:
    wp = workpieces.get("box")
    person = _person(wp)
    failed = _Report(False, (_sander_on(CORNER, "sander_geom–wp_1_protector_0"),))
    view = build_view(TaskModel(wp.scan("rgbd", seed=0).points), person.condition, "plan_validate")
    answers = [person.approve(replace(view, validation=failed)) for _ in range(4)]
    assert answers == [False, False, False, True]  # the fourth: gives up, deploys
    assert person.retries == 3 and person.exp.validation_failures == 4
    assert person.exp.approved is False
    assert _person(wp).approve(replace(view, validation=_Report(True))) is True
