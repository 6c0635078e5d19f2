"""Algorithm 1 of the paper: contact-point-guided RANSAC over a set of shape primitives.

Each iteration t samples S ⊂ CP, fits every primitive M to S, splits the object points OP and
contact points CP into inliers (distance < τ), scores the hypothesis by eq. 1

    ς = (|OI| / |OP| + |CI| / |CP|) / D_M,

recomputes the score of the current best θ* against the *current* CP (contact points change
between iterations), and, when the hypothesis scores higher, refits it by least squares to its
object inliers OI and makes it the best.
"""

from __future__ import annotations

import copy
import warnings
from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt
from scipy.spatial import cKDTree

from segmentation.errors import ContactPointsFarWarning, SegmentationError
from segmentation.io import validate_points
from segmentation.primitives import PRIMITIVES, Primitive, get_primitive
from segmentation.primitives.base import Columns, Model
from segmentation.result import SegmentationResult
from workpieces import as_rng

DEFAULT_PRIMITIVES: tuple[str, ...] = ("line", "plane", "sphere", "poly2", "poly3")


@dataclass(frozen=True)
class _Best:
    """θ* in the segmenter's centred frame, with its object inliers (fixed while OP is)."""

    name: str
    model: Model
    object_inliers: np.ndarray
    object_fraction: float


class ContactPointSegmenter:
    """Interactive segmentation of ``object_points`` guided by contact points (Algorithm 1).

    ``object_points`` (N, 3) metres, world frame (OP; copied when the caller's array would be
    shared, so editing it or the contact arrays passed in later changes nothing); ``tau`` the inlier threshold τ in metres;
    ``primitives`` names from `PRIMITIVES` (or `Primitive` instances) forming the set 𝓜;
    ``seed`` (int or `numpy.random.Generator`, whose current state is copied) seeds the one random
    source (same seed and same calls, same results; `reset` rewinds it).

    ``dimensions`` maps primitive names to D_M of eq. 1. The default is each primitive's
    manifold dimension (line 1; plane, sphere, poly2, poly3 2). Reading of the paper: D_M
    "penalize[s] higher dimensional models" with the rationale that "inliers of a simple model
    like a line are also inliers of a higher-dimensional model like a plane" — a line is a
    1-manifold contained in the 2-manifold plane, so the dimension meant is the manifold's. The
    alternative reading, D_M = number of parameters (line 4, plane 3, sphere 4, poly2 6, poly3
    10), was not chosen: it would rank a plane above a line (3 < 4), contradicting the stated
    rationale, and would make poly3 — the model the paper reports as winning in all test-object
    cases — almost unwinnable. Supply ``dimensions`` to use another reading.

    Sampling: each iteration draws one random subset S of CP of the size the largest fittable
    primitive needs; a primitive with ``min_samples`` m is fitted to the first m points of S.
    Primitives needing more points than CP holds are skipped and named in
    ``result.unfittable``, as are those whose every sample in the step was degenerate.

    Refit: when the least-squares refit to OI is degenerate (returns None), the sample model
    θ is kept as θ*. Inlier tests on OP run in float32 on coordinates centred on OP's centroid
    (precision ~1e-7 m at metre scale, far below τ), prepared once (`Columns`), compared in
    squared form without square roots; contact points are tested in float64.

    ``far_m``: contact points farther than this from every object point raise a
    `ContactPointsFarWarning` (default 5 τ); they are still used.

    ``refit_rounds``: the paper refits θ* once, to the object inliers of the winning hypothesis
    (the default, 1). Larger values repeat "collect the inliers of the refit, refit again" up
    to that many times — local optimisation in the manner of LO-RANSAC (Chum, Matas & Kittler
    2003), an extension beyond Algorithm 1 that lets a model fitted near the contacts grow over
    the whole smooth surface (see docs/perf/segmentation.md for its effect).
    """

    def __init__(
        self,
        object_points: npt.ArrayLike,
        tau: float = 0.005,
        primitives: Sequence[str | Primitive] = DEFAULT_PRIMITIVES,
        seed: int | np.random.Generator | None = 0,
        *,
        dimensions: Mapping[str, float] | None = None,
        far_m: float | None = None,
        refit_rounds: int = 1,
    ) -> None:
        op = validate_points(object_points, what="object_points", min_count=3)
        if isinstance(object_points, np.ndarray) and np.may_share_memory(op, object_points):
            op = op.copy()  # ours: editing the caller's array afterwards changes nothing
        op.flags.writeable = False
        if not (isinstance(tau, int | float) and np.isfinite(tau) and tau > 0):
            raise SegmentationError(f"tau must be a positive distance in metres; got {tau!r}")
        self.tau = float(tau)
        self.primitives: tuple[Primitive, ...] = _make_primitives(primitives)
        self.dimensions: dict[str, float] = _make_dimensions(self.primitives, dimensions)
        if far_m is None:
            far_m = 5 * self.tau
        if not (np.isfinite(far_m) and far_m > 0):
            raise SegmentationError(f"far_m must be a positive distance in metres; got {far_m!r}")
        self.far_m = float(far_m)
        if isinstance(refit_rounds, bool) or not isinstance(refit_rounds, int) or refit_rounds < 1:
            raise SegmentationError(f"refit_rounds must be an integer >= 1; got {refit_rounds!r}")
        self.refit_rounds = refit_rounds
        extent = float(np.ptp(op, axis=0).max())
        if tau >= extent:
            raise SegmentationError(
                f"tau = {tau!r} m is not smaller than the extent of the object points "
                f"({extent:.4g} m, the longest side of their bounding box), so every point "
                "would be an inlier of any model; tau is an inlier distance in metres "
                "(default 0.005): check the units of tau and of the cloud"
            )
        # one random source of our own: a Generator passed in is copied (its state at this
        # moment), so the caller's stream is not advanced and `reset` can rewind ours
        rng = as_rng(seed, allow_none=True, error=SegmentationError)
        self._rng_start = copy.deepcopy(rng.bit_generator.state)
        self._rng = np.random.Generator(type(rng.bit_generator)())
        self._rng.bit_generator.state = copy.deepcopy(self._rng_start)
        self._op = op
        self._origin = op.mean(axis=0)
        self._cols = Columns.of(op - self._origin)
        self._tree: cKDTree | None = None
        self._cp = np.empty((0, 3))
        self._best: _Best | None = None
        self._history: list[tuple[np.ndarray, _Best | None]] = []
        self._iteration = 0

    # ----------------------------------------------------------------- contact points
    @property
    def object_points(self) -> np.ndarray:
        """OP (N, 3), world frame: a read-only view of the segmenter's own copy."""
        return self._op.view()

    @property
    def contact_points(self) -> np.ndarray:
        """CP (k, 3), world frame, in the order given (a copy)."""
        return self._cp.copy()

    def add_contact_points(self, points: npt.ArrayLike) -> None:
        """Append contact points (k, 3) metres, world frame, to CP."""
        pts = np.asarray(points, dtype=float) if not isinstance(points, np.ndarray) else points
        if isinstance(pts, np.ndarray) and pts.ndim == 1 and pts.shape == (3,):
            pts = pts[None, :]
        new = validate_points(pts, what="contact points", min_count=1)
        self._warn_if_far(new)
        self._push()
        self._cp = np.vstack([self._cp, new])  # a new array: the caller's is not kept

    def remove_contact_points(self, indices: int | Sequence[int] | npt.ArrayLike) -> None:
        """Remove the contact points at ``indices`` (positions in `contact_points`)."""
        idx = np.atleast_1d(np.asarray(indices))
        k = self._cp.shape[0]
        if idx.size == 0:
            raise SegmentationError("remove_contact_points needs at least one index; got none")
        if not np.issubdtype(idx.dtype, np.integer):
            raise SegmentationError(
                f"contact point indices must be integers; got {idx.dtype} values {idx.tolist()}"
            )
        bad = idx[(idx < 0) | (idx >= k)]
        if bad.size:
            raise SegmentationError(
                f"contact point index {int(bad[0])} out of range; have {k} contact points"
                + (f" (indices 0..{k - 1})" if k else "")
            )
        self._push()
        self._cp = np.delete(self._cp, idx, axis=0)

    def undo(self) -> None:
        """Revert the last add/remove: CP and θ* return to what they were before it."""
        if not self._history:
            raise SegmentationError("nothing to undo: no contact points were added or removed")
        self._cp, self._best = self._history.pop()

    def reset(self) -> None:
        """Forget CP, θ*, the history and the iteration count; re-seed (as if newly built)."""
        self._rng.bit_generator.state = copy.deepcopy(self._rng_start)
        self._cp = np.empty((0, 3))
        self._best = None
        self._history.clear()
        self._iteration = 0

    def _push(self) -> None:
        self._history.append((self._cp, self._best))

    def _warn_if_far(self, new: np.ndarray) -> None:
        if self._tree is None:
            self._tree = cKDTree(self._op)  # built on first use: construction stays cheap
        dist, _ = self._tree.query(new)
        far = np.flatnonzero(dist > self.far_m)
        if far.size:
            worst = far[np.argmax(dist[far])]
            warnings.warn(
                ContactPointsFarWarning(
                    f"{far.size} of {new.shape[0]} contact point(s) lie farther than "
                    f"{self.far_m:.4g} m from every object point (farthest: row {worst}, "
                    f"{dist[worst]:.4g} m); check that they are in metres, world frame"
                ),
                stacklevel=3,
            )

    # ----------------------------------------------------------------- scoring
    def _count_object_inliers(self, model: Model) -> int:
        return int(np.count_nonzero(model.within(self._cols, self.tau)))

    def _object_mask(self, model: Model) -> np.ndarray:
        return np.asarray(model.within(self._cols, self.tau), dtype=bool)

    def _contact_mask(self, model: Model, cp_c: np.ndarray) -> np.ndarray:
        return np.asarray(model.distance(cp_c) < self.tau)

    def score(self, object_fraction: float, contact_inliers: int, name: str) -> float:
        """Eq. 1: ``(|OI|/|OP| + |CI|/|CP|) / D_M`` for the current CP."""
        k = self._cp.shape[0]
        return (object_fraction + contact_inliers / k) / self.dimensions[name]

    # ----------------------------------------------------------------- Algorithm 1
    def step(self, iterations: int = 1) -> SegmentationResult:
        """Run ``iterations`` iterations of Algorithm 1 on the current CP; return M*, θ*, inliers."""
        if isinstance(iterations, bool) or not isinstance(iterations, int | np.integer):
            raise SegmentationError(f"iterations must be an integer >= 1; got {iterations!r}")
        if iterations < 1:
            raise SegmentationError(f"iterations must be an integer >= 1; got {iterations}")
        k = self._cp.shape[0]
        if k == 0:
            raise SegmentationError(
                "no contact points: add at least 2 with add_contact_points before step()"
            )
        cp_c = self._cp - self._origin
        fittable = [p for p in self.primitives if p.min_samples <= k]
        unfittable: dict[str, str] = {
            p.name: f"needs {p.min_samples} contact points; have {k}"
            for p in self.primitives
            if p.min_samples > k
        }
        produced = {p.name: False for p in fittable}
        sample_size = max((p.min_samples for p in fittable), default=0)
        for _ in range(int(iterations)):
            self._iteration += 1
            if not fittable:
                continue
            sample = cp_c[self._rng.choice(k, size=sample_size, replace=False)]
            for prim in fittable:
                theta = prim.fit(sample[: prim.min_samples])
                if theta is None:
                    continue
                produced[prim.name] = True
                frac = self._count_object_inliers(theta) / self._op.shape[0]
                s = self.score(frac, int(self._contact_mask(theta, cp_c).sum()), prim.name)
                if s > self._best_score(cp_c):
                    self._accept(prim, theta)
        for prim in fittable:
            if not produced[prim.name]:
                why = prim.degeneracy(cp_c)
                unfittable[prim.name] = (
                    f"contact points unusable: {why}"
                    if why
                    else f"every sampled subset was degenerate in {iterations} iteration(s)"
                )
        return self._result(cp_c, unfittable)

    def _best_score(self, cp_c: np.ndarray) -> float:
        """ς of θ* against the current CP, recomputed (its OP fraction is fixed while OP is)."""
        if self._best is None:
            return -np.inf
        ci = int(self._contact_mask(self._best.model, cp_c).sum())
        return self.score(self._best.object_fraction, ci, self._best.name)

    def _accept(self, prim: Primitive, theta: Model) -> None:
        """θ* <- refit of θ to its object inliers (θ itself if the refit is degenerate).

        With ``refit_rounds`` > 1 the inliers of the refit are collected again and refitted,
        up to that many times (stopping early at a degenerate refit).
        """
        model = theta
        for _ in range(self.refit_rounds):
            mask = self._object_mask(model)
            refit = prim.refit(self._op[mask] - self._origin, model) if mask.any() else None
            if refit is None:
                break
            model = refit
        mask = self._object_mask(model)
        self._best = _Best(prim.name, model, mask, np.count_nonzero(mask) / mask.shape[0])

    def _result(self, cp_c: np.ndarray, unfittable: dict[str, str]) -> SegmentationResult:
        k = cp_c.shape[0]
        if self._best is None:
            return SegmentationResult(
                None, None, 0.0, np.zeros(self._op.shape[0], bool), np.zeros(k, bool),
                self._iteration, unfittable,
            )  # fmt: skip
        best = self._best
        ci = self._contact_mask(best.model, cp_c)
        return SegmentationResult(
            model=best.name,
            params=best.model.translated(self._origin),
            score=self.score(best.object_fraction, int(ci.sum()), best.name),
            object_inliers=best.object_inliers.copy(),
            contact_inliers=ci,
            iteration=self._iteration,
            unfittable=unfittable,
        )


def _make_primitives(primitives: Sequence[str | Primitive]) -> tuple[Primitive, ...]:
    if isinstance(primitives, str):
        primitives = (primitives,)
    out: list[Primitive] = []
    for p in primitives:
        out.append(p if isinstance(p, Primitive) else get_primitive(p))
    if not out:
        raise SegmentationError(
            f"primitives must name at least one primitive; known: {', '.join(PRIMITIVES)}"
        )
    names = [p.name for p in out]
    dup = sorted({n for n in names if names.count(n) > 1})
    if dup:
        raise SegmentationError(f"primitives must be distinct; repeated: {', '.join(dup)}")
    return tuple(out)


def _make_dimensions(
    prims: tuple[Primitive, ...], dimensions: Mapping[str, float] | None
) -> dict[str, float]:
    dims = {p.name: float(p.dimension) for p in prims}
    for name, value in (dimensions or {}).items():
        if name not in dims:
            raise SegmentationError(
                f"dimensions names {name!r}, which is not among the primitives used; "
                f"used: {', '.join(dims)}"
            )
        if not (np.isfinite(value) and value > 0):
            raise SegmentationError(
                f"dimensions[{name!r}] must be a positive number (D_M of eq. 1); got {value!r}"
            )
        dims[name] = float(value)
    return dims
