"""The pad's tool axis is the plane under its footprint, not the noisy normal at its centre."""

from __future__ import annotations

import numpy as np
import pytest

from planning.pad_normals import disc_offsets, footprint_normals
from planning.raster import raster_path


def _angles_deg(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    c = np.clip(np.einsum("ij,ij->i", a / np.linalg.norm(a, axis=1, keepdims=True), b), -1, 1)
    return np.degrees(np.arccos(c))


def test_disc_has_its_centre_and_rings_at_the_pad_radius() -> None:
    d = disc_offsets(0.025)
    r = np.linalg.norm(d, axis=1)
    assert r.min() == 0.0
    assert r.max() == pytest.approx(0.025)
    np.testing.assert_allclose(d.mean(axis=0), 0.0, atol=1e-15)


def test_plane_gives_its_own_normal_from_a_wrong_start() -> None:
    n_true = np.array([0.2, -0.1, 1.0]) / np.linalg.norm([0.2, -0.1, 1.0])

    def onto_plane(q: np.ndarray) -> np.ndarray:
        return q - (q @ n_true)[:, None] * n_true

    pos = np.linspace(-0.05, 0.05, 11)[:, None] * np.array([[1.0, 0.0, -0.2]])
    pos = onto_plane(pos)
    rng = np.random.default_rng(0)
    start = n_true + rng.normal(0, 0.08, (11, 3))  # several degrees off, like a mesh's
    out = footprint_normals(pos, start, 0.025, onto_plane)
    assert _angles_deg(start, np.tile(n_true, (11, 1))).max() > 3.0
    assert _angles_deg(out, np.tile(n_true, (11, 1))).max() < 1e-6


def test_sphere_gives_the_radial_normal_oriented_like_the_start() -> None:
    R = 0.06

    def onto_sphere(q: np.ndarray) -> np.ndarray:
        return R * q / np.linalg.norm(q, axis=1, keepdims=True)

    th = np.radians([0.0, 30.0, 50.0])
    radial = np.column_stack([np.sin(th), np.zeros(3), np.cos(th)])
    start = -radial + np.array([0.05, 0.05, 0.0])  # inward and a little off: sign kept
    out = footprint_normals(R * radial, start, 0.025, onto_sphere)
    # the disc re-laid in each fitted plane: a start ~4° off converges to within 0.05°
    assert _angles_deg(out, -radial).max() < 0.05


def test_raster_pose_normals_are_smooth_on_a_jittery_plane_model() -> None:
    """A model whose normals jitter (like a Poisson mesh's facets) gives a path whose tool axes
    are the plane's and do not drift along the passes."""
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
    assert _angles_deg(n, np.tile([0.0, 0.0, 1.0], (len(n), 1))).max() < 1e-6
