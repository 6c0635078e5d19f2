"""The pad's tool axis is the plane under its footprint, not the noisy normal at its centre."""

from __future__ import annotations

import numpy as np
from scipy.spatial import cKDTree

from planning.pad_normals import footprint_normals
from planning.raster import raster_path


def _angles_deg(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    c = np.clip(np.einsum("ij,ij->i", a, b), -1.0, 1.0)
    return np.degrees(np.arccos(c))


def test_noisy_plane_gives_its_true_normal_along_a_pass() -> None:
    rng = np.random.default_rng(0)
    tilt = np.radians(20.0)
    true_n = np.array([-np.sin(tilt), 0.0, np.cos(tilt)])
    u = np.array([np.cos(tilt), 0.0, np.sin(tilt)])
    v = np.array([0.0, 1.0, 0.0])
    ab = rng.uniform(-0.07, 0.07, size=(4000, 2))
    pts = ab[:, :1] * u + ab[:, 1:] * v + rng.normal(0, 0.001, (4000, 1)) * true_n
    # per-point normals as noisy as a Poisson mesh's (several degrees)
    noisy = true_n + rng.normal(0, 0.08, (4000, 3))
    noisy /= np.linalg.norm(noisy, axis=1, keepdims=True)
    pass_pts = np.linspace(-0.04, 0.04, 17)[:, None] * u
    idx = cKDTree(pts).query(pass_pts)[1]
    out = footprint_normals(pass_pts, noisy[idx], cKDTree(pts), 0.025)
    assert _angles_deg(noisy[idx], np.tile(true_n, (17, 1))).max() > 3.0
    err = _angles_deg(out, np.tile(true_n, (17, 1)))
    assert err.max() < 1.0
    # the tool axis does not drift along the straight pass
    assert _angles_deg(out[:-1], out[1:]).max() < 0.5


def test_sphere_cap_centre_takes_the_radial_normal_and_keeps_orientation() -> None:
    rng = np.random.default_rng(1)
    R = 0.06
    d = rng.normal(size=(20000, 3))
    d /= np.linalg.norm(d, axis=1, keepdims=True)
    d = d[d[:, 2] > 1 / 3]  # the test object's cap: 70.5° from the pole
    pts = R * d
    theta = np.radians(30.0)
    radial = np.array([[np.sin(theta), 0.0, np.cos(theta)]])
    flipped = -radial  # the given orientation decides the sign
    out = footprint_normals(R * radial, flipped, cKDTree(pts), 0.025)
    assert _angles_deg(out, -radial)[0] < 1.0


def test_too_few_points_under_the_footprint_keep_the_given_normal() -> None:
    pts = np.array([[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]])
    n = np.array([[0.0, 0.0, 1.0]])
    out = footprint_normals(np.zeros((1, 3)), n, cKDTree(pts), 0.1)
    np.testing.assert_array_equal(out, n)


def test_raster_pose_normals_are_smooth_on_a_noisy_plane_model() -> None:
    """A model whose normals jitter (like a Poisson mesh's) gives a path whose in-contact
    tool axes stay within a degree of the plane's."""
    rng = np.random.default_rng(2)
    xy = rng.uniform(0.0, 0.14, size=(3000, 2))
    pts = np.column_stack([xy, np.zeros(len(xy))])

    class Jitter:
        def project(self, p: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
            q = np.array(p, dtype=float)
            q[:, 2] = 0.0
            n = np.tile([0.0, 0.0, 1.0], (len(q), 1)) + rng.normal(0, 0.08, (len(q), 3))
            return q, n

    path = raster_path(pts, tool_radius=0.025, model=Jitter())
    n = path.normals[path.in_contact]
    assert _angles_deg(n, np.tile([0.0, 0.0, 1.0], (len(n), 1))).max() < 1.0
