"""The WorkpieceLike protocol: built-in and user workpieces satisfy it; other objects do not."""

from __future__ import annotations

import inspect

import numpy as np
import pytest

import workpieces
from workpieces import UserWorkpiece, WorkpieceLike, missing_members
from workpieces.protocol import WORKPIECE_MEMBERS


def _user() -> UserWorkpiece:
    rng = np.random.default_rng(0)
    xy = rng.uniform(-0.2, 0.2, (400, 2))
    pts = np.column_stack([xy, np.full(len(xy), 0.05)])
    labels = np.where(xy[:, 0] > 0, "target", "other")
    return UserWorkpiece("slab", pts, labels)


@pytest.mark.parametrize("name", workpieces.names())
def test_every_built_in_workpiece_is_workpiece_like(name):
    wp = workpieces.get(name)
    assert isinstance(wp, WorkpieceLike)
    assert missing_members(wp) == ()


def test_a_user_workpiece_is_workpiece_like():
    wp = _user()
    assert isinstance(wp, WorkpieceLike)
    assert missing_members(wp) == ()
    assert wp.default_tool in workpieces.TOOLS


def test_an_object_lacking_members_is_not_and_the_missing_ones_are_named():
    class Half:
        name = "half"
        targets = ("top",)

        def mesh(self):
            return None

    assert not isinstance(Half(), WorkpieceLike)
    missing = missing_members(Half())
    assert "parts" in missing and "sample_surface" in missing and "default_tool" in missing
    assert "name" not in missing and "mesh" not in missing and "targets" not in missing
    assert not isinstance(object(), WorkpieceLike)
    assert missing_members(object()) == WORKPIECE_MEMBERS


def test_the_member_list_is_the_protocols():
    # WORKPIECE_MEMBERS (used for error messages) must list exactly what the protocol declares.
    declared = {
        n
        for n, v in vars(WorkpieceLike).items()
        if not n.startswith("_") and (inspect.isfunction(v) or isinstance(v, property))
    }
    assert declared == set(WORKPIECE_MEMBERS)
