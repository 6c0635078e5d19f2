"""Algorithm 1: eq. 1 against hand computations, the iteration semantics (θ* is re-scored when
CP changes), determinism, the streaming API and every bad input of issue 2 section 4."""

from __future__ import annotations

import warnings

import numpy as np
import pytest

from segmentation import (
    ContactPointSegmenter,
    ContactPointsFarWarning,
    PlaneModel,
    PlanePrimitive,
    PointCloudError,
    SegmentationError,
    SegmentationResult,
    UnknownPrimitiveError,
)


def two_planes(n: int = 4000, seed: int = 0) -> tuple[np.ndarray, np.ndarray]:
    """A floor z = 0 (70 % of the points, x, y in [-0.5, 0.5]) and a wall x = 0.6 (30 %)."""
    rng = np.random.default_rng(seed)
    nf = int(0.7 * n)
    floor = np.column_stack([rng.uniform(-0.5, 0.5, (nf, 2)), np.zeros(nf)])
    wall = np.column_stack(
        [np.full(n - nf, 0.6), rng.uniform(-0.5, 0.5, n - nf), rng.uniform(0.1, 0.6, n - nf)]
    )
    return np.vstack([floor, wall]), np.r_[np.ones(nf, bool), np.zeros(n - nf, bool)]


# ---------------------------------------------------------------------------- eq. 1
def test_score_matches_a_hand_computation():
    # OP: 6 points on z = 0 and 4 far above; CP: 3 on z = 0, 1 off it
    op = np.array(
        [[0, 0, 0], [1, 0, 0], [0, 1, 0], [1, 1, 0], [2, 0, 0], [0, 2, 0],
         [0, 0, 1], [5, 5, 3], [-4, 2, 7], [3, -3, -5]], dtype=float,
    )  # fmt: skip
    cp = np.array([[0.2, 0.2, 0], [0.8, 0.1, 0], [0.3, 0.9, 0], [0.5, 0.5, 0.5]])
    seg = ContactPointSegmenter(op, tau=0.01, primitives=("plane",), seed=1, far_m=10)
    seg.add_contact_points(cp)
    res = seg.step(iterations=40)  # all 4 triples of CP get sampled
    assert res.model == "plane"
    np.testing.assert_allclose(abs(res.params.normal[2]), 1, atol=1e-12)
    # (|OI|/|OP| + |CI|/|CP|) / D_M = (6/10 + 3/4) / 2
    assert res.score == pytest.approx((6 / 10 + 3 / 4) / 2)
    np.testing.assert_array_equal(res.object_inliers, [True] * 6 + [False] * 4)
    np.testing.assert_array_equal(res.contact_inliers, [True, True, True, False])

    seg3 = ContactPointSegmenter(
        op, tau=0.01, primitives=("plane",), seed=1, far_m=10, dimensions={"plane": 3}
    )
    seg3.add_contact_points(cp)
    assert seg3.step(40).score == pytest.approx((6 / 10 + 3 / 4) / 3)


def test_line_wins_when_it_explains_all_contacts():
    # contacts along one edge of the floor: the line scores (|OI|/|OP| + 1)/1 >= any surface
    op, _ = two_planes()
    cp = np.column_stack([np.linspace(-0.4, 0.4, 8), np.zeros(8), np.zeros(8)])
    seg = ContactPointSegmenter(op, tau=0.005, seed=0)
    seg.add_contact_points(cp)
    res = seg.step(30)
    assert res.model == "line"
    assert res.contact_inliers.all()
    assert res.score == pytest.approx(res.object_inliers.mean() + 1.0)


def test_plane_wins_when_contacts_are_coplanar():
    op, floor = two_planes()
    rng = np.random.default_rng(4)
    cp = np.column_stack([rng.uniform(-0.4, 0.4, (10, 2)), np.zeros(10)])
    seg = ContactPointSegmenter(op, tau=0.005, seed=0)
    seg.add_contact_points(cp)
    res = seg.step(30)
    assert res.model in {"plane", "poly2", "poly3", "sphere"}
    iou = (res.object_inliers & floor).sum() / (res.object_inliers | floor).sum()
    assert iou > 0.99


# ---------------------------------------------------------------------------- iteration semantics
def test_best_model_is_rescored_and_replaced_when_contradicting_contacts_arrive():
    op, floor = two_planes()
    rng = np.random.default_rng(2)
    seg = ContactPointSegmenter(op, tau=0.005, primitives=("plane",), seed=3, far_m=0.1)
    seg.add_contact_points(np.column_stack([rng.uniform(-0.4, 0.4, (3, 2)), np.zeros(3)]))
    first = seg.step(5)
    assert first.object_inliers[floor].all() and not first.object_inliers[~floor].any()
    assert first.score == pytest.approx((0.7 + 1.0) / 2)
    # 20 contacts on the wall contradict the floor plane
    wall_cp = np.column_stack(
        [np.full(20, 0.6), rng.uniform(-0.4, 0.4, 20), rng.uniform(0.15, 0.55, 20)]
    )
    seg.add_contact_points(wall_cp)
    # re-scored against the current CP the floor drops to (0.7 + 3/23) / 2 < wall's (0.3 + 20/23) / 2
    # (a frozen score, (0.7 + 1) / 2 = 0.85, could never be beaten: the replacement below happens
    # only because θ* is re-scored against the current CP)
    rescored = seg.step(1)
    on_floor = rescored.object_inliers[floor].all()
    expected = (0.7 + 3 / 23) / 2 if on_floor else (0.3 + 20 / 23) / 2
    assert rescored.score == pytest.approx(expected)
    final = seg.step(40)
    assert final.object_inliers[~floor].all() and not final.object_inliers[floor].any()
    assert final.score == pytest.approx((0.3 + 20 / 23) / 2)
    np.testing.assert_array_equal(final.contact_inliers, [False] * 3 + [True] * 20)


def test_refit_to_object_inliers_improves_on_the_sample():
    rng = np.random.default_rng(0)
    op = np.column_stack([rng.uniform(-0.5, 0.5, (5000, 2)), rng.normal(0, 0.001, 5000)])
    cp = np.column_stack([rng.uniform(-0.1, 0.1, (3, 2)), rng.normal(0, 0.002, 3)])
    seg = ContactPointSegmenter(op, tau=0.005, primitives=("plane",), seed=0)
    seg.add_contact_points(cp)
    res = seg.step(1)
    # one sample of three noisy points is tilted; the least-squares refit to OI is nearly z = 0
    sample = PlanePrimitive().fit(cp)
    assert abs(res.params.normal[2]) > abs(sample.normal[2])
    assert res.params.normal[2] == pytest.approx(1.0, abs=1e-5)


class _NoRefitPlane(PlanePrimitive):
    """A plane whose refit is always degenerate (as when the inliers collapse)."""

    def refit(self, points, model=None):
        return None


def test_degenerate_refit_keeps_the_sample_model():
    op, _ = two_planes()
    cp = np.array([[0.0, 0.0, 0.001], [0.3, 0.0, -0.001], [0.0, 0.3, 0.0]])
    seg = ContactPointSegmenter(op, tau=0.005, primitives=(_NoRefitPlane(),), seed=0)
    seg.add_contact_points(cp)
    res = seg.step(1)
    sample = PlanePrimitive().fit(cp)
    np.testing.assert_allclose(res.params.normal, sample.normal, atol=1e-12)
    assert res.params.offset == pytest.approx(sample.offset, abs=1e-12)


# ---------------------------------------------------------------------------- determinism and API
def test_same_seed_same_result_and_reset_restarts():
    op, _ = two_planes(seed=5)
    rng = np.random.default_rng(9)
    cp = op[rng.choice(len(op), 12, replace=False)] + rng.normal(0, 0.001, (12, 3))

    def run(seg: ContactPointSegmenter) -> SegmentationResult:
        seg.add_contact_points(cp[:6])
        seg.step(3)
        seg.add_contact_points(cp[6:])
        return seg.step(5)

    a = run(ContactPointSegmenter(op, seed=42))
    b = run(ContactPointSegmenter(op, seed=42))
    assert a.model == b.model and a.score == b.score and a.iteration == b.iteration == 8
    np.testing.assert_array_equal(a.object_inliers, b.object_inliers)
    seg = ContactPointSegmenter(op, seed=42)
    run(seg)
    seg.reset()
    assert seg.contact_points.shape == (0, 3)
    c = run(seg)
    np.testing.assert_array_equal(a.object_inliers, c.object_inliers)
    assert c.iteration == 8


def test_result_is_frozen_and_in_world_frame():
    op, floor = two_planes()
    shift = np.array([1000.0, -2000.0, 500.0])
    cp = np.array([[0.0, 0.0, 0.0], [0.3, 0.0, 0.0], [0.0, 0.3, 0.0], [0.2, 0.2, 0.0]])
    seg = ContactPointSegmenter(op + shift, primitives=("plane",), seed=0)
    seg.add_contact_points(cp + shift)
    res = seg.step(5)
    # far from the origin the float32 inlier test still separates floor from wall exactly
    np.testing.assert_array_equal(res.object_inliers, floor)
    assert isinstance(res.params, PlaneModel)
    assert res.params.distance((shift + np.array([0.1, 0.1, 0.0]))[None])[0] < 1e-6
    with pytest.raises(AttributeError):
        res.score = 1.0  # type: ignore[misc]


def test_add_remove_undo():
    op, _ = two_planes()
    seg = ContactPointSegmenter(op, seed=0)
    seg.add_contact_points([[0.0, 0.0, 0.0], [0.1, 0.0, 0.0], [0.0, 0.1, 0.0]])
    seg.add_contact_points([0.2, 0.2, 0.0])  # a single point (3,) is accepted
    assert seg.contact_points.shape == (4, 3)
    seg.remove_contact_points([0, 2])
    np.testing.assert_array_equal(seg.contact_points, [[0.1, 0, 0], [0.2, 0.2, 0]])
    seg.undo()
    assert seg.contact_points.shape == (4, 3)
    seg.undo()
    assert seg.contact_points.shape == (3, 3)


def test_undo_restores_the_best_model_of_before_the_edit():
    op, floor = two_planes()
    seg = ContactPointSegmenter(op, primitives=("plane",), seed=0, far_m=0.1)
    seg.add_contact_points([[0.0, 0.0, 0.0], [0.1, 0.0, 0.0], [0.0, 0.1, 0.0]])
    before = seg.step(3)
    rng = np.random.default_rng(0)
    seg.add_contact_points(
        np.column_stack([np.full(20, 0.6), rng.uniform(-0.4, 0.4, 20), rng.uniform(0.15, 0.55, 20)])
    )
    assert not seg.step(40).object_inliers[floor].any()
    seg.undo()
    again = seg.step(1)
    np.testing.assert_array_equal(again.object_inliers, before.object_inliers)
    assert again.score == pytest.approx(before.score)


# ---------------------------------------------------------------------------- unfittable
def test_too_few_contacts_name_the_skipped_primitives():
    op, _ = two_planes()
    seg = ContactPointSegmenter(op, seed=0)
    seg.add_contact_points([[0.0, 0.0, 0.0], [0.2, 0.0, 0.0]])
    res = seg.step(2)
    assert res.model == "line"
    assert res.unfittable == {
        "plane": "needs 3 contact points; have 2",
        "sphere": "needs 4 contact points; have 2",
        "poly2": "needs 6 contact points; have 2",
        "poly3": "needs 10 contact points; have 2",
    }


def test_collinear_contacts_keep_the_line_running_and_say_why_the_rest_cannot():
    op, _ = two_planes()
    cp = np.column_stack([np.linspace(-0.3, 0.3, 12), np.zeros(12), np.zeros(12)])
    seg = ContactPointSegmenter(op, seed=0)
    seg.add_contact_points(cp)
    res = seg.step(5)
    assert res.model == "line"
    assert set(res.unfittable) == {"plane", "sphere", "poly2", "poly3"}
    assert all(
        why == "contact points unusable: points are collinear" for why in res.unfittable.values()
    )


def test_identical_contacts_fit_nothing_and_say_so():
    op, _ = two_planes()
    seg = ContactPointSegmenter(op, seed=0)
    seg.add_contact_points(np.tile([0.1, 0.1, 0.0], (12, 1)))
    res = seg.step(3)
    assert res.model is None and res.params is None and not res.found
    assert res.score == 0.0 and not res.object_inliers.any()
    assert set(res.unfittable) == {"line", "plane", "sphere", "poly2", "poly3"}
    assert res.unfittable["line"] == "contact points unusable: all points coincide"


# ---------------------------------------------------------------------------- bad input
def test_far_contacts_warn_with_the_distance():
    op, _ = two_planes()
    seg = ContactPointSegmenter(op, tau=0.005, seed=0)
    with pytest.warns(
        ContactPointsFarWarning,
        match=r"1 of 2 contact point\(s\) lie farther than 0.025 m .*row 1, 2 m\)",
    ):
        seg.add_contact_points([[0.0, 0.0, 0.0], [0.0, 0.0, -2.0]])
    assert seg.contact_points.shape == (2, 3)  # still used
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        seg.add_contact_points([[0.1, 0.1, 0.004]])  # near: no warning


@pytest.mark.parametrize("tau", [0, -0.01, float("nan"), float("inf"), "5mm"])
def test_tau_must_be_positive(tau):
    with pytest.raises(
        SegmentationError,
        match=rf"^tau must be a positive distance in metres; got {tau!r}$".replace(
            "(", r"\("
        ).replace(")", r"\)"),
    ):
        ContactPointSegmenter(np.zeros((10, 3)), tau=tau)


def test_tau_must_be_smaller_than_the_cloud():
    op, _ = two_planes()  # 1.1 m across
    with pytest.raises(
        SegmentationError,
        match=r"tau = 5\.0 m is not smaller than the extent of the object points \(1\.1 m, .*units",
    ):
        ContactPointSegmenter(op, tau=5.0)
    with pytest.raises(SegmentationError, match=r"extent of the object points \(0 m"):
        ContactPointSegmenter(np.zeros((10, 3)), tau=0.005)
    ContactPointSegmenter(op, tau=1.0)  # large but below the extent: accepted


def test_unknown_primitive_is_listed():
    with pytest.raises(
        UnknownPrimitiveError,
        match=r"^unknown primitive 'cylinder'; known: line, plane, sphere, poly2, poly3$",
    ):
        ContactPointSegmenter(np.zeros((10, 3)), primitives=("plane", "cylinder"))


def test_primitive_set_errors():
    with pytest.raises(SegmentationError, match="primitives must name at least one primitive"):
        ContactPointSegmenter(np.zeros((10, 3)), primitives=())
    with pytest.raises(SegmentationError, match="primitives must be distinct; repeated: plane"):
        ContactPointSegmenter(np.zeros((10, 3)), primitives=("plane", "plane"))
    with pytest.raises(
        SegmentationError, match=r"dimensions names 'cone', which is not among the primitives used"
    ):
        ContactPointSegmenter(np.zeros((10, 3)), dimensions={"cone": 2})
    with pytest.raises(
        SegmentationError,
        match=r"dimensions\['line'\] must be a positive number \(D_M of eq. 1\); got 0",
    ):
        ContactPointSegmenter(np.zeros((10, 3)), dimensions={"line": 0})


@pytest.mark.parametrize(
    ("points", "message"),
    [
        (np.zeros((0, 3)), r"^object_points must contain at least 3 points; got 0$"),
        (np.zeros((120, 2)), r"^object_points must have shape \(N, 3\); got \(120, 2\)$"),
        (np.zeros(3), r"^object_points must have shape \(N, 3\); got \(3,\)$"),
        (np.zeros((2, 3)), r"^object_points must contain at least 3 points; got 2$"),
        (
            np.array([[0, 0, 0], [1, np.nan, 0], [0, 1, 0]]),
            r"^object_points must be finite; got 1 non-finite value \(first at row 1\)$",
        ),
        (np.array([[0, 0, 0], [1, 0, np.inf], [0, 1, 0]]), r"must be finite"),
    ],
)
def test_bad_object_points(points, message):
    with pytest.raises(PointCloudError, match=message):
        ContactPointSegmenter(points)


@pytest.mark.parametrize(
    ("points", "message"),
    [
        (np.zeros((0, 3)), r"^contact points must contain at least 1 point; got 0$"),
        (np.zeros((5, 2)), r"^contact points must have shape \(N, 3\); got \(5, 2\)$"),
        (
            [[0.0, np.nan, 0.0]],
            r"^contact points must be finite; got 1 non-finite value \(first at row 0\)$",
        ),
    ],
)
def test_bad_contact_points(points, message):
    seg = ContactPointSegmenter(two_planes()[0])
    with pytest.raises(PointCloudError, match=message):
        seg.add_contact_points(points)
    assert seg.contact_points.shape == (0, 3)


def test_bad_calls():
    seg = ContactPointSegmenter(two_planes()[0])
    with pytest.raises(
        SegmentationError,
        match=r"^no contact points: add at least 2 with add_contact_points before step\(\)$",
    ):
        seg.step()
    with pytest.raises(SegmentationError, match=r"^nothing to undo"):
        seg.undo()
    seg.add_contact_points([[0.0, 0.0, 0.0], [0.1, 0.0, 0.0]])
    with pytest.raises(SegmentationError, match=r"^iterations must be an integer >= 1; got 0$"):
        seg.step(0)
    with pytest.raises(SegmentationError, match=r"^iterations must be an integer >= 1; got 1.5$"):
        seg.step(1.5)  # type: ignore[arg-type]
    with pytest.raises(
        SegmentationError,
        match=r"^contact point index 2 out of range; have 2 contact points \(indices 0..1\)$",
    ):
        seg.remove_contact_points([2])
    with pytest.raises(SegmentationError, match=r"^contact point indices must be integers"):
        seg.remove_contact_points([0.5])
    with pytest.raises(SegmentationError, match=r"far_m must be a positive distance"):
        ContactPointSegmenter(two_planes()[0], far_m=-1)


def test_refit_rounds_repeat_the_refit_on_the_new_inliers():
    rng = np.random.default_rng(8)
    # a gently curved height field: the sample plane's band grows with every refit round
    xy = rng.uniform(-0.5, 0.5, (6000, 2))
    op = np.column_stack([xy, 0.05 * xy[:, 0] ** 2])
    cp = np.array([[0.0, 0.0, 0.0], [0.05, 0.0, 0.05 * 0.05**2], [0.0, 0.05, 0.0]])
    plane = PlanePrimitive()
    seg1 = ContactPointSegmenter(op, primitives=("plane",), seed=0)
    seg3 = ContactPointSegmenter(op, primitives=("plane",), seed=0, refit_rounds=3)
    for seg in (seg1, seg3):
        seg.add_contact_points(cp)
    r1, r3 = seg1.step(1), seg3.step(1)
    # by hand: fit the sample, then three times "inliers of the current model -> refit"
    model = plane.fit(cp)
    expected = []
    for _ in range(3):
        model = plane.refit(op[model.distance(op) < 0.005])
        expected.append(model)
    np.testing.assert_allclose(r1.params.normal, expected[0].normal, atol=1e-6)
    np.testing.assert_allclose(r3.params.normal, expected[2].normal, atol=1e-6)
    assert r3.object_inliers.sum() > r1.object_inliers.sum()


@pytest.mark.parametrize("rounds", [0, -1, 1.5, True])
def test_refit_rounds_must_be_a_positive_integer(rounds):
    with pytest.raises(
        SegmentationError, match=rf"^refit_rounds must be an integer >= 1; got {rounds!r}$"
    ):
        ContactPointSegmenter(np.zeros((10, 3)), refit_rounds=rounds)


def test_a_generator_seed_is_copied_not_advanced():
    op, _ = two_planes(seed=5)
    cp = op[np.random.default_rng(1).choice(len(op), 12, replace=False)]
    gen = np.random.default_rng(77)
    state = gen.bit_generator.state
    a = ContactPointSegmenter(op, seed=gen)
    a.add_contact_points(cp)
    ra = a.step(4)
    assert gen.bit_generator.state == state  # the caller's stream is untouched
    b = ContactPointSegmenter(op, seed=np.random.default_rng(77))
    b.add_contact_points(cp)
    np.testing.assert_array_equal(b.step(4).object_inliers, ra.object_inliers)
    a.reset()
    a.add_contact_points(cp)
    np.testing.assert_array_equal(a.step(4).object_inliers, ra.object_inliers)


def test_the_segmenter_owns_its_input():
    """Editing the caller's object and contact arrays afterwards changes nothing."""
    op, _ = two_planes(seed=3)
    rng = np.random.default_rng(3)
    cp = op[rng.choice(len(op), 8, replace=False)] + rng.normal(0, 0.001, (8, 3))
    pristine_op, pristine_cp = op.copy(), cp.copy()

    def run(seg: ContactPointSegmenter, first: np.ndarray, second: np.ndarray):
        seg.add_contact_points(first)
        seg.step(4)
        seg.add_contact_points(second)
        return seg.step(4)

    reference = run(ContactPointSegmenter(pristine_op, seed=7), pristine_cp[:5], pristine_cp[5:])

    seg = ContactPointSegmenter(op, seed=7)
    first, second = cp[:5], cp[5:]  # views into the caller's cp
    seg.add_contact_points(first)
    seg.step(4)
    op[:] = 99.0  # the caller reuses its buffers
    first[:] = -5.0
    seg.add_contact_points(second)
    second[:] = 7.0
    result = seg.step(4)
    assert result.model == reference.model and result.score == reference.score
    np.testing.assert_array_equal(result.object_inliers, reference.object_inliers)
    np.testing.assert_array_equal(seg.object_points, pristine_op)
    np.testing.assert_array_equal(seg.contact_points, pristine_cp)
    with pytest.raises(ValueError, match="read-only"):
        seg.object_points[0, 0] = 1.0
    returned = seg.contact_points
    returned[:] = 0.0  # a copy
    np.testing.assert_array_equal(seg.contact_points, pristine_cp)


@pytest.mark.parametrize("seed", [-1, 1.5, True, "0"])
def test_a_seed_that_is_not_one_is_refused(seed):
    with pytest.raises(
        SegmentationError, match=r"^seed must be an int >= 0, a numpy Generator or None"
    ):
        ContactPointSegmenter(two_planes()[0], seed=seed)
