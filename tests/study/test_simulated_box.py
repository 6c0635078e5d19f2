"""The simulated participant's S2 crop on the box study's HMD scan, against the pipeline's.

The box study validated no session while the pipeline's hmd box case validated every seed:
the participant's rectangles left the rim of the Poisson surface over the box's edges (the
1.6 m top does not fit the HMD's field of view) and the protectors (inside the top's
rectangle in the image). The pipeline's crop (`interfaces.pipeline.simulated_crop`) is the
reference: it removes every vertex off the top by more than max(1 cm, tau).
"""

from __future__ import annotations

import numpy as np
import pytest

import workpieces
from interfaces import TaskConfig, TaskModel, build_view, get_condition
from interfaces.participant import Done, display_camera
from interfaces.pipeline import simulated_crop
from study.simulated import SimulatedParticipant, SimulationParams, Traits

TAU = 0.02  # the box protocol's


@pytest.fixture(scope="module")
def box_task() -> tuple[workpieces.Workpiece, TaskModel]:
    wp = workpieces.get("box")
    scan = wp.scan("hmd", seed=3)
    task = TaskModel(scan.points, TaskConfig(seed=0, tau=TAU, iterations_per_update=200))
    task.add_contact_points(wp.sample_contacts("top", 8, seed=0))
    return wp, task


def test_the_participants_rectangles_remove_what_the_pipelines_crop_removes(box_task) -> None:
    wp, task = box_task
    surface = task.surface
    reference = simulated_crop(task, wp, "top")
    assert reference is not None
    off_before = np.zeros(len(surface.vertices), bool)
    off_before[reference.vertices] = True
    condition = get_condition("H-H")
    params = SimulationParams.from_mapping({"behaviour": {"max_edits": 12}})
    person = SimulatedParticipant(
        workpiece=wp,
        target="top",
        condition=condition,
        params=params,
        traits=Traits.sample(params, 0),
        seed=0,
        tau=TAU,
    )
    camera = display_camera(condition, wp)
    edits = 0
    while True:
        act = person.edit(build_view(task, condition, "edit", camera=camera))
        if isinstance(act, Done):
            break
        task.crop(act)
        edits += 1
    assert 1 <= edits <= 12
    left = task.cropped.vertices
    # off the top by the pipeline's rule: a tenth of the surface or less is left of the
    # ~30 % the pipeline removes (before the fix: 24 %, the rim and protectors untouched)
    off_after = ~wp.region_mask(left, "top", tol_m=max(0.01, TAU))
    assert off_before.mean() > 0.2
    assert off_after.mean() < 0.12
    beyond = (np.abs(left[:, 0]) > 0.8) | (np.abs(left[:, 1]) > 0.225)  # past the top's edges
    assert (
        beyond.sum()
        < 0.35
        * ((np.abs(surface.vertices[:, 0]) > 0.8) | (np.abs(surface.vertices[:, 1]) > 0.225)).sum()
    )
    # and the target is kept: at least 80 % of the vertices the pipeline's crop keeps
    assert len(left) >= 0.8 * int((~off_before).sum())
