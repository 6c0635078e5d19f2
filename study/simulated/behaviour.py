"""A simulated participant: intent = the target region, acting through the condition's means.

It gives contacts the way the condition allows (hand-guided strokes on the robot, taps on the
tablet with screen-space noise, air taps in the HMD with angular noise inside its field of
view), stops by the rule its feedback allows, removes what it sees outside its intent with
imprecise screen rectangles, approves a path that validated, and answers questionnaires from
the latent model in `study.simulated.responses`, fed by what it experienced. Everything random
comes from one seeded generator per session and one per participant (`Traits`).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Iterator, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

import robot
from analysis.questionnaires import builtin_registry
from interfaces import Condition, CropEdit
from interfaces.participant import HMD_FOV_DEG, ContactInput, Done, View
from interfaces.pipeline import CROP_TOLERANCE_M, iou
from study.simulated.params import SimulationParams
from study.simulated.responses import Experience, answer_questionnaire
from study.simulated.screen import (
    aim_hmd,
    crop_rectangles,
    fragment_rectangle,
    fragments,
    in_view,
    pick,
    px_per_deg,
)
from study.simulated.traits import Traits
from workpieces import as_rng

__all__ = ["SimulatedParticipant"]

_SAMPLES: dict[tuple[str, str], tuple[NDArray[np.float64], NDArray[np.float64]]] = {}
#: the intent mask of the displayed cloud (one cloud per study and process)
_INTENT: dict[tuple[str, str, int, int], tuple[NDArray[np.float64], NDArray[np.bool_]]] = {}


def target_samples(workpiece: Any, target: str) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Dense surface samples of the target (points, normals), cached per process."""
    key = (workpiece.name, target)
    if key not in _SAMPLES:
        sample = workpiece.sample_surface(0.01, seed=0)
        mask = sample.mask(target)
        _SAMPLES[key] = (sample.points[mask], sample.normals[mask])
    return _SAMPLES[key]


@dataclass
class _Frame:
    """The target's principal frame: centre, axes and the inset extents along them."""

    center: NDArray[np.float64]
    axes: NDArray[np.float64]
    uv: NDArray[np.float64]
    lo: NDArray[np.float64]
    hi: NDArray[np.float64]


def _frame(points: NDArray[np.float64]) -> _Frame:
    center = points.mean(axis=0)
    _, _, vt = np.linalg.svd(points - center, full_matrices=False)
    uv = (points - center) @ vt[:2].T
    lo, hi = np.quantile(uv, [0.1, 0.9], axis=0)
    return _Frame(center, vt[:2], uv, lo, hi)


def _touched_spots(
    report: Any,
    on_excluded: Callable[[NDArray[np.float64]], NDArray[np.bool_]],
    spacing_m: float = 0.05,
) -> list[NDArray[np.float64]]:
    """Where a validation's replay showed the tool on an excluded region, one point per
    ``spacing_m`` cell: the pad on it (``excluded_region``) and also the sander or the arm
    against it (``robot_environment`` contacts where ``on_excluded`` says the spot is on an
    excluded region). A person watching the replay sees the sander's body bump the
    protector as plainly as the pad; the box study's participant boxed only the pad's
    spots, and the sander hit the same protector again after the retry (P06 R-H, P08 R-H/D,
    P10 H-H of the 10-participant study)."""
    spots: dict[tuple[int, ...], NDArray[np.float64]] = {}
    for c in getattr(report, "collisions", ()) or ():
        kind = getattr(c, "kind", "")
        pos = np.asarray(c.position, dtype=float)
        if kind == "excluded_region" or (
            kind == "robot_environment" and bool(on_excluded(pos[None])[0])
        ):
            spots.setdefault(tuple(np.floor(pos / spacing_m).astype(int)), pos)
    return list(spots.values())


class SimulatedParticipant:
    """One simulated participant in one session (a condition), seeded.

    ``workpiece``/``target``: the intent. ``traits``: the person (same in every condition).
    ``position``: 0-based position of the session in the participant's order (practice).
    ``tau``: the task's inlier threshold (metres): in S2 a surface vertex looks "on" the intent
    within `CROP_TOLERANCE_M` of it, or within tau when larger, the rule of the pipeline's
    simulated crop (`interfaces.pipeline.simulated_crop`): the surface of a noisy scan waves
    by about tau, and a person keeps it where it lies over the target.
    """

    simulated = True

    def __init__(
        self,
        *,
        workpiece: Any,
        target: str,
        condition: Condition,
        params: SimulationParams,
        traits: Traits,
        seed: int,
        position: int = 0,
        tau: float = 0.0,
    ) -> None:
        self.wp = workpiece
        self.target = target
        self.condition = condition
        self.params = params
        self.traits = traits
        self.rng = as_rng(seed)
        self.position = position
        self.on_tolerance_m = max(CROP_TOLERANCE_M, float(tau))
        self.exp = Experience(condition=condition)
        self._clock = 0.0
        self._pending = 0.0
        self._speed = traits.speed_factor * (1.0 - params.timing.practice * position)
        self._points, self._normals = target_samples(workpiece, target)
        self._frame = _frame(self._points)
        self._inset = np.all(
            (self._frame.uv >= self._frame.lo) & (self._frame.uv <= self._frame.hi), axis=1
        )
        self._looked_rounds = 0
        self._given = 0
        self._retry = 0
        #: the last failed validation showed no spot to box: crop a rim in this round
        self._rim_due = False
        #: where the S3 replay showed the pad on an excluded region (boxed in the retry round)
        self._touched: list[NDArray[np.float64]] = []
        self._edits_this_round = 0
        self._head: Any = None
        self._eye = np.asarray(workpiece.viewpoints[0].eye, dtype=float)
        self._planned_taps = self._plan_taps()

    # ------------------------------------------------------------------ time
    def _spend(self, seconds: float) -> None:
        self._pending += seconds * self._speed

    def think_time_s(self) -> float:
        out, self._pending = self._pending, 0.0
        self._clock += out
        return out

    # ------------------------------------------------------------------ perception
    def _intent(self, cloud: NDArray[np.float64]) -> NDArray[np.bool_]:
        """Which displayed points lie on the intended region (the person sees the real piece)."""
        # a fingerprint of the cloud: each session's TaskModel holds its own copy of it
        key = (
            self.wp.name,
            self.target,
            len(cloud),
            hash(cloud[:: max(1, len(cloud) // 64)].tobytes()),
        )
        if key not in _INTENT:
            _INTENT.clear()  # one cloud per study and process
            _INTENT[key] = (cloud, self.wp.region_mask(cloud, self.target))
        return _INTENT[key][1]

    def _perceived_match(self, view: View) -> float | None:
        """How well the highlighted inliers match the intent, as this person judges it."""
        if view.inlier_mask is None or view.object_points is None:
            return None
        intent = self._intent(view.object_points)
        inl = view.inlier_mask
        if self.condition.edit_and_validate:  # what is too much can be cropped in S2
            truth = float((inl & intent).sum() / max(1, intent.sum()))
        else:
            truth = iou(inl, intent)
        sd = self.params.behaviour.perception_sd
        if self.condition.feedback_display == "hmd":
            sd *= self.params.behaviour.hmd_perception_factor
        perceived = float(np.clip(truth + self.rng.normal(0.0, sd), 0.0, 1.0))
        self.exp.perceived_match = perceived
        return perceived

    # ------------------------------------------------------------------ S1 contacts
    def contacts(self, view: View) -> ContactInput | Done:
        b, t = self.params.behaviour, self.params.timing
        robot_input = self.condition.input_device == "robot"
        planned = b.planned_strokes if robot_input else b.planned_taps
        most = b.max_strokes if robot_input else b.max_taps
        timing = self.condition.feedback_timing
        if view.message:
            self.exp.errors_seen += 1
        if self._given >= planned:
            if timing == "none" or self._given >= most:
                return Done()
            if view.shows_feedback:
                self.exp.updates_seen += 1
                self._spend(t.discrete_look_s if timing == "discrete" else t.look_s)
                match = self._perceived_match(view)
                if match is not None and match >= b.satisfied_iou:
                    return Done()
                if timing == "discrete":
                    if self._looked_rounds >= b.discrete_extra_rounds:
                        return Done()
                    self._looked_rounds += 1
            elif timing == "discrete":
                return Done()  # look at the result first
        elif view.shows_feedback and timing == "continuous":
            self.exp.updates_seen += 1
            self._spend(t.look_s * 0.5)  # a glance while demonstrating
        self._given += 1
        if robot_input:
            return self._stroke(extra=self._given > planned)
        return self._tap(view, extra=self._given > planned)

    def _stroke(self, *, extra: bool) -> ContactInput:
        b, t = self.params.behaviour, self.params.timing
        fr = self._frame
        if extra:
            frac = float(self.rng.uniform(0.1, 0.9))
        else:
            n = b.planned_strokes
            frac = 0.5 if n == 1 else 0.15 + 0.7 * (self._given - 1) / (n - 1)
            frac += float(self.rng.normal(0.0, 0.03))
        v = fr.lo[1] + (fr.hi[1] - fr.lo[1]) * frac
        u = np.linspace(fr.lo[0], fr.hi[0], 8)
        if self._given % 2 == 0:
            u = u[::-1]
        idx = [int(np.argmin((fr.uv[:, 0] - uu) ** 2 + (fr.uv[:, 1] - v) ** 2)) for uu in u]
        waypoints = self._points[idx]
        force = self.traits.press_force_n * float(np.exp(self.rng.normal(0.0, 0.05)))
        speed = self.traits.stroke_speed_m_s
        stroke = robot.Stroke(waypoints, speed_m_s=speed, press_force_n=force)
        length = float(np.linalg.norm(np.diff(waypoints, axis=0), axis=1).sum())
        self.exp.strokes += 1
        self.exp.stroke_length_m += length
        self.exp.work_nm += length * force
        self._spend(t.grab_robot_s)  # the stroke itself is timed by the simulation
        return ContactInput("robot", strokes=(stroke,))

    def _plan_taps(self) -> NDArray[np.int64]:
        """Target samples a person taps first: spread out over the inset target (FPS)."""
        cand = np.flatnonzero(self._inset)
        if len(cand) == 0:
            cand = np.arange(len(self._points))
        pts = self._points[cand]
        chosen = [int(self.rng.integers(len(cand)))]
        dist = np.linalg.norm(pts - pts[chosen[0]], axis=1)
        for _ in range(self.params.behaviour.max_taps - 1):
            nxt = int(np.argmax(dist))
            chosen.append(nxt)
            dist = np.minimum(dist, np.linalg.norm(pts - pts[nxt], axis=1))
        return cand[np.asarray(chosen)]

    def _tap_target(self, view: View, extra: bool) -> NDArray[np.float64]:
        if extra and view.inlier_mask is not None and view.object_points is not None:
            missing = np.flatnonzero(self._intent(view.object_points) & ~view.inlier_mask)
            if len(missing):
                return view.object_points[int(self.rng.choice(missing))]
        return self._points[self._planned_taps[(self._given - 1) % len(self._planned_taps)]]

    def _tap(self, view: View, *, extra: bool) -> ContactInput:
        b, t = self.params.behaviour, self.params.timing
        if view.camera is None or view.object_points is None:
            raise ValueError(f"condition {self.condition.name!r} shows no cloud to tap on")
        aim = self._tap_target(view, extra)
        hmd = self.condition.input_device == "hmd"
        if hmd:
            if self._head is None:
                self._head = view.camera
            if not in_view(self._head, aim[None], margin=0.1)[0]:
                self._head = aim_hmd(self._eye, aim)
                self.exp.head_turns += 1
                self._spend(t.head_turn_s)
            camera = self._head
            sd_px = px_per_deg(camera, b.hmd_tap_sd_deg)
            radius = px_per_deg(camera, b.hmd_pick_radius_deg)
            tap_s = t.hmd_tap_s
        else:
            camera = view.camera
            sd_px, radius, tap_s = b.tablet_tap_sd_px, b.tablet_pick_radius_px, t.tablet_tap_s
        uv, _ = camera.project(aim[None])
        for _attempt in range(4):
            self._spend(tap_s)
            self.exp.taps += 1
            noisy = uv[0] + self.rng.normal(0.0, sd_px, 2)
            hit = pick(camera, view.object_points, noisy, radius)
            if hit is not None:
                break
            self.exp.missed_taps += 1
            self._spend(t.missed_tap_s)
        if hit is None:  # nothing picked after four tries: tap the nearest visible point
            proj, _ = camera.project(view.object_points)
            with np.errstate(invalid="ignore"):
                hit = int(np.nanargmin(((proj - uv[0]) ** 2).sum(axis=1)))
        return ContactInput(self.condition.input_device, points=view.object_points[hit][None])

    # ------------------------------------------------------------------ S2 edit
    def edit(self, view: View) -> CropEdit | Done:
        b, t = self.params.behaviour, self.params.timing
        if view.surface is None or view.camera is None:
            return Done()
        if view.message:
            self.exp.errors_seen += 1
        if self._edits_this_round >= b.max_edits:
            return Done()
        vertices = view.surface.vertices
        self._spend(t.look_s)
        off = ~self.wp.region_mask(vertices, self.target, tol_m=self.on_tolerance_m)
        piece = fragments(view.surface.triangles, len(vertices))
        rim_round = self._rim_due
        if self._touched:  # where the replay showed the pad on a protector: box it first
            spot = self._touched.pop(0)
            near = np.linalg.norm(vertices - spot, axis=1) <= b.touched_radius_m
            if near.sum() >= b.min_spare_vertices:
                boxed = self._box_spot(view.camera, vertices, near)
                if boxed is not None:
                    self._edits_this_round += 1
                    self.exp.edits += 1
                    self._spend(t.edit_s)
                    return CropEdit(screen_rect=boxed[0], camera=boxed[1])
        tidy = off.mean() < b.min_off_target_fraction
        # what the task says to spare (the box's protectors) is cropped to the last patch
        spare = off & self._on_excluded(vertices)
        outside = not tidy or rim_round or int(spare.sum()) >= b.min_spare_vertices
        unwanted = spare if tidy and not rim_round else off
        if not outside and not piece.any():
            return Done()
        rects: list[tuple[float, float, float, float]] = []
        camera = view.camera
        for camera in self._looks(view.camera, vertices, unwanted | piece):
            # only what is on the display can be boxed in it
            vis = in_view(camera, vertices)
            here = unwanted | self._rim(camera, vertices, off, vis) if rim_round else unwanted
            if outside:
                rects = crop_rectangles(
                    camera,
                    vertices[vis],
                    here[vis],
                    margin_px=b.edit_margin_px,
                    sd_px=b.edit_sd_px,
                    rng=self.rng,
                    min_vertices=b.min_spare_vertices if unwanted is spare else 20,
                )
            if not rects and piece.any():  # what is left apart from the main surface goes too
                rect = fragment_rectangle(camera, vertices, piece, sd_px=b.edit_sd_px, rng=self.rng)
                rects = [] if rect is None else [rect]
            if rects:
                break
        if rim_round:  # the rim is cropped once per failed validation that showed no spot
            self._rim_due = False
        if not rects:
            return Done()
        self._edits_this_round += 1
        self.exp.edits += 1
        self._spend(t.edit_s)
        return CropEdit(screen_rect=rects[0], camera=camera)

    def _looks(
        self, display: Any, vertices: NDArray[np.float64], unwanted: NDArray[np.bool_]
    ) -> Iterator[Any]:
        """The views the person edits in, one after the other until one shows something to
        box: the display's; in the HMD, whose field of view holds a part of the surface at a
        time, first a step back until the whole surface is in view (then the rim is a few
        rectangles, as on a screen), then the head turned to the parts with the most unwanted
        surface, fullest first (at most `BehaviourParams.max_looks`, each a head turn)."""
        if self.condition.feedback_display != "hmd":
            yield display
            return
        t = self.params.timing
        center = vertices.mean(axis=0)
        for back in (1.0, 1.25, 1.5, 1.75, 2.0, 2.5, 3.0):
            eye = center + back * (self._eye - center)
            whole = aim_hmd(eye, center)
            if in_view(whole, vertices, margin=0.05).all():
                self.exp.head_turns += 1
                self._spend(t.head_turn_s + (back - 1.0) * t.step_back_s)
                yield whole
                break
        pts = vertices[unwanted] if unwanted.any() else vertices
        dist = float(np.linalg.norm(pts.mean(axis=0) - self._eye))
        cell = max(0.05, dist * math.tan(math.radians(HMD_FOV_DEG[1] / 2.0)))
        _, inverse, counts = np.unique(
            np.floor(pts / cell).astype(np.int64), axis=0, return_inverse=True, return_counts=True
        )
        for k in np.argsort(-counts, kind="stable")[: self.params.behaviour.max_looks]:
            self.exp.head_turns += 1
            self._spend(t.head_turn_s)
            yield aim_hmd(self._eye, pts[inverse.ravel() == k].mean(axis=0))

    def _box_spot(
        self, display: Any, vertices: NDArray[np.float64], near: NDArray[np.bool_]
    ) -> tuple[tuple[float, float, float, float], Any] | None:
        """A rectangle around the surface near a touched spot, in the first view that holds
        it (with the person's imprecision), and that view's camera."""
        b = self.params.behaviour
        for camera in self._looks(display, vertices, near):
            vis = in_view(camera, vertices)
            rects = crop_rectangles(
                camera,
                vertices[vis],
                near[vis],
                margin_px=b.edit_margin_px,
                sd_px=b.edit_sd_px,
                rng=self.rng,
                min_vertices=b.min_spare_vertices,
                max_cover=1.0,
            )
            if rects:
                return rects[0], camera
        return None

    def _on_excluded(self, vertices: NDArray[np.float64]) -> NDArray[np.bool_]:
        """(V,) vertices on an excluded region (within the on-tolerance): the person knows
        the real piece, and the task says what to spare."""
        near = np.zeros(len(vertices), bool)
        for region in self.wp.excluded:
            near |= self.wp.region_mask(vertices, region, tol_m=self.on_tolerance_m)
        return near

    def _rim(
        self, camera: Any, vertices: NDArray[np.float64], off: NDArray[np.bool_], vis: Any
    ) -> NDArray[np.bool_]:
        """After a failed validation: a rim ``retry_margin_px`` x retries inside the intent's
        edges in this view (edges the view cuts, at the image border, are not the intent's)."""
        uvv, _ = camera.project(vertices)
        onp = uvv[~off & vis]
        if len(onp) == 0:
            return np.zeros(len(vertices), bool)
        inset = self.params.behaviour.retry_margin_px * self._retry
        lo = np.nanquantile(onp, 0.01, axis=0)
        hi = np.nanquantile(onp, 0.99, axis=0)
        size = np.array([camera.width, camera.height], dtype=float)
        lo = np.where(lo > inset, lo + inset, -np.inf)
        hi = np.where(hi < size - inset, hi - inset, np.inf)
        with np.errstate(invalid="ignore"):
            return ~off & vis & ~np.all((uvv >= lo) & (uvv <= hi), axis=1)

    # ------------------------------------------------------------------ S3 approve, deploy
    def approve(self, view: View) -> bool:
        t = self.params.timing
        self._spend(t.validate_look_s + t.approve_s)
        rep = view.validation
        ok = True if rep is None else bool(getattr(rep, "ok", False))
        if not ok:
            self.exp.validation_failures += 1
            if self._retry >= self.params.behaviour.max_retries:
                self.exp.approved = False
                return True  # gives up and deploys what there is
            self._retry += 1
            self._edits_this_round = 0
            self._touched = _touched_spots(rep, self._on_excluded)
            # where the replay shows the tool on a protector, the person crops there; a rim
            # all round (coverage lost everywhere) only when it shows no such spot
            self._rim_due = not self._touched
        self.exp.approved = ok
        return ok

    def observe(self, view: View) -> None:
        if view.stage == "intro":
            self._spend(self.params.timing.intro_s)
            return
        if view.deployed is not None:
            self.exp.coverage = float(view.deployed.get("coverage", 0.0))
            self.exp.off_target_m2 = float(view.deployed.get("off_target_area_m2", 0.0))
            self.exp.deployed = bool(view.deployed.get("ran", 1.0))
        if view.message:
            self.exp.errors_seen += 1

    # ------------------------------------------------------------------ questionnaires
    def answer(self, questionnaire: str, items: Sequence[str]) -> dict[str, float]:
        q = builtin_registry().get(questionnaire)
        self.exp.time_s = self._clock + self._pending
        answers = answer_questionnaire(
            q, items, self.exp, self.traits, self.params.responses, self.rng
        )
        return answers

    @property
    def retries(self) -> int:
        return self._retry
