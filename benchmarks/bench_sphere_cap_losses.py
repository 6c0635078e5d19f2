"""Where the dome's coverage goes: the cell's bound, the plan, the executed run, per sector.

Run on demand (not part of the test suite):

    MUJOCO_GL=egl PYTHONPATH=. .venv/bin/python benchmarks/bench_sphere_cap_losses.py \
        [--seeds 5] [--demonstrate]

Each seed runs `interfaces.run_pipeline` on the test object's ``sphere_cap`` (rgbd, sampled
contacts unless ``--demonstrate``) and keeps the validator's executed run (a measurement shim
around `robot.validation._coverage` in this process only). On the validator's dense samples of
the cap it reports, as target shares: the bound of `bench_sphere_cap_reach` (usable pad
centres on the true geometry, axis on the normal) with the pad on the surface and with the pad
face as deep as the run pressed it (its median); the planned path's footprint; the executed
footprint (the validator's coverage); and per azimuth sector (toward the open side, the
freeform part, the block, the front) and polar band what the plan misses and the execution
loses. Of the samples the execution loses it says which the footprint's depth rule (normal
offset <= r / 4) excludes though a pad position lies within r tangentially (the pad pressed
into the dome), and which no pad position came within r of.
"""

from __future__ import annotations

import argparse
import os
from typing import Any

import numpy as np
from bench_sphere_cap_reach import CENTRE, SECTORS, lift, neighbours, touched
from scipy.spatial import cKDTree

import interfaces
import planning
import robot
import robot.validation as rv
import workpieces
from interfaces.task import TaskConfig
from planning import WALL_CLEARANCE_M
from planning.clearance import STACK_AXIS_LAG_M, body_blocked
from planning.coverage import densify
from workpieces.test_object import BASE_M, DOME_RADIUS_M

RUN: dict[str, Any] = {}


def _keep_run() -> None:
    """Keep the validator's executed run (cell, log, reference, counted ticks)."""
    inner = rv._coverage

    def shim(cell, log, ref, executed, target, feed, spacing):  # type: ignore[no-untyped-def]
        idx = rv.contact_ticks(executed, max(1, round(0.002 / max(feed * ref.dt_c, 1e-9))))
        RUN.update(cell=cell, log=log, ref=ref, executed=executed, idx=idx)
        return inner(cell, log, ref, executed, target, feed, spacing)

    rv._coverage = shim


def usable_centres(r: float) -> np.ndarray:
    """Pad centres on the dome whose tool stack clears the neighbours (bench_sphere_cap_reach)."""
    tool = robot.ToolSpec.of(workpieces.get("test_object").default_tool)
    rim = np.degrees(np.arccos((BASE_M - CENTRE[2]) / DOME_RADIUS_M))
    a, b = np.meshgrid(
        np.radians(np.arange(0.0, rim, 1.0)), np.radians(np.arange(0.0, 360.0, 4.0)), indexing="ij"
    )
    ab = np.column_stack([a.ravel(), b.ravel()])
    p, _ = lift(ab)
    above = p[:, 2] - r * np.sin(ab[:, 0]) >= BASE_M - 1e-4
    free = ~body_blocked(
        ab, lift, neighbours(), tool.body_cylinders(), WALL_CLEARANCE_M, STACK_AXIS_LAG_M
    )
    return p[free & above]


def depth_excluded(pts: np.ndarray, nrm: np.ndarray, pad: np.ndarray, r: float) -> np.ndarray:
    """(N,) True where a densified pad position lies within r tangentially of the sample."""
    tree = cKDTree(pad)
    out = np.zeros(len(pts), dtype=bool)
    for i, near in enumerate(tree.query_ball_point(pts, r=float(np.hypot(r, r)))):
        if near:
            off = pad[near] - pts[i]
            along = off @ nrm[i]
            out[i] = bool((np.sum(off * off, axis=1) - along**2 <= r * r).any())
    return out


def one_seed(seed: int, demonstrate: bool, centres: np.ndarray) -> dict[str, Any]:
    wp = workpieces.get("test_object")
    tau = workpieces.SENSORS["rgbd"].suggested_tau_m
    result = interfaces.run_pipeline(
        workpiece="test_object",
        region="sphere_cap",
        sensor="rgbd",
        demonstrate=demonstrate,
        config=TaskConfig(seed=seed, tau=tau, tool=wp.default_tool),
        render=False,
    )
    cell, log, ref, ex, idx = (RUN[k] for k in ("cell", "log", "ref", "executed", "idx"))
    s = cell.dense_samples(0.005)
    m = np.asarray(s.mask("sphere_cap"), dtype=bool)
    pts, nrm = np.asarray(s.points)[m], np.asarray(s.normals)[m]
    r = cell.tool.pad_radius_m
    kw: dict[str, Any] = dict(
        tool_radius=r, area_per_point_m2=float(s.area_per_point_m2), normals=nrm
    )
    everything = np.ones(len(pts), dtype=bool)
    plan = planning.coverage(result.task.path, pts, everything, **kw).covered_mask
    pad = np.asarray(log.pad_position, dtype=float)
    done = planning.coverage(pad[idx], pts, everything, in_contact=ex[idx], **kw).covered_mask
    moving = ref.force_mode & ~ref.dwell
    sink = -float(
        np.median(np.einsum("ij,ij->i", pad[moving] - ref.position[moving], ref.normal[moving]))
    )
    unit = (centres - CENTRE) / DOME_RADIUS_M
    bound = touched(centres, pts, nrm, r)
    pressed = touched(centres - sink * unit, pts, nrm, r)
    lost = plan & ~done
    on = ex[idx]
    seg = np.stack([pad[idx][:-1][on[:-1] & on[1:]], pad[idx][1:][on[:-1] & on[1:]]], axis=1)
    by_depth = lost & depth_excluded(pts, nrm, densify(seg, 0.05 * r), r)
    d = pts - CENTRE
    theta = np.degrees(np.arccos(np.clip(d[:, 2] / np.linalg.norm(d, axis=1), -1, 1)))
    phi = np.mod(np.degrees(np.arctan2(d[:, 1], d[:, 0])) + 45.0, 360.0) - 45.0
    return dict(
        seed=seed,
        bound=bound.mean(),
        pressed=pressed.mean(),
        plan=plan.mean(),
        done=done.mean(),
        sink_mm=sink * 1e3,
        lost=lost.mean(),
        lost_depth=by_depth.mean(),
        masks=(bound, pressed, plan, done, lost),
        theta=theta,
        phi=phi,
    )


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, default=5)
    parser.add_argument("--demonstrate", action="store_true")
    args = parser.parse_args()
    os.environ.setdefault("MUJOCO_GL", "egl")
    _keep_run()
    r = robot.ToolSpec.of(workpieces.get("test_object").default_tool).pad_radius_m
    centres = usable_centres(r)
    rows = [one_seed(s, args.demonstrate, centres) for s in range(args.seeds)]
    for w in rows:
        print(
            f"seed {w['seed']}: bound {w['bound']:.3f}, pressed {w['sink_mm']:.1f} mm "
            f"{w['pressed']:.3f}; planned {w['plan']:.3f}; executed {w['done']:.3f}; lost in "
            f"execution {w['lost']:.3f}, by the depth rule {w['lost_depth']:.3f}"
        )
    keys = ("bound", "pressed", "plan", "done", "lost", "lost_depth", "sink_mm")
    med = {k: float(np.median([w[k] for w in rows])) for k in keys}
    print("median: " + ", ".join(f"{k} {v:.3f}" for k, v in med.items()))
    print("per sector (median over seeds): bound / pressed / planned / executed; lost")
    for name, (lo, hi) in SECTORS.items():
        vals = []
        for w in rows:
            sec = (w["phi"] >= lo) & (w["phi"] < hi)
            vals.append([float(x[sec].mean()) for x in w["masks"]])
        b, p, pl, dn, ls = np.median(np.array(vals), axis=0)
        print(f"   {name}: {b:.3f} / {p:.3f} / {pl:.3f} / {dn:.3f}; {ls:.3f}")
    print("per polar band (median over seeds): planned misses, execution loses")
    for lo in range(0, 80, 10):
        vals = []
        for w in rows:
            band = (w["theta"] >= lo) & (w["theta"] < lo + 10)
            if band.any():
                vals.append([1.0 - w["masks"][2][band].mean(), w["masks"][4][band].mean()])
        if vals:
            miss, ls = np.median(np.array(vals), axis=0)
            print(f"   {lo:2d}-{lo + 10} deg: {miss:.3f}, {ls:.3f}")


if __name__ == "__main__":
    main()
