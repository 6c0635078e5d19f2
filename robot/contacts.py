"""Contact bookkeeping: pad–workpiece forces and robot–environment collisions.

:func:`scan_contacts` classifies the current step. In a long simulation, :class:`ContactRecorder`
copies the raw contact arrays of chosen steps (a few array reads each) and classifies all of
them afterwards in one vectorised pass (:class:`ContactLog`), so the loop pays no per-step
Python classification. Both use the same classification (:func:`_classify`).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import mujoco
import numpy as np

if TYPE_CHECKING:
    from robot.workcell import WorkCell

__all__ = ["ContactLog", "ContactRecorder", "ContactScan", "scan_contacts"]

ENV, WORKPIECE, ROBOT, PAD = 0, 1, 2, 3
_ROWS = np.arange(3)


@dataclass(frozen=True)
class ContactScan:
    """Contacts of one simulation step."""

    pad_force_n: float  # total normal force pad–workpiece (mj_contactForce)
    pad_force_world: np.ndarray  # (3,) net contact force on the pad, world frame
    pad_center: np.ndarray  # (3,) normal-force-weighted mean contact position (zeros if none)
    pad_points: np.ndarray  # (c, 3) pad–workpiece contact positions
    pad_parts: tuple[str, ...]  # workpiece part of each pad contact
    collisions: tuple[tuple[str, str, np.ndarray], ...]  # (robot geom, other geom, position)


@dataclass(frozen=True)
class ContactLog:
    """Contacts of the recorded steps (T of them, in recording order), classified.

    Per step ``t`` (row of the (T, …) arrays, recorded with label ``labels[t]``): the pad's
    total normal force and net force (world) against the workpiece and its pressure centre.
    Per pad–workpiece contact: position, the step's row, the workpiece part. Per collision
    (robot × environment other than pad–workpiece; in each step's contact order): the step's
    row, the robot geom and the other geom (names) and the position.
    """

    labels: np.ndarray  # (T,) int
    pad_force_n: np.ndarray  # (T,)
    pad_force_world: np.ndarray  # (T, 3)
    pad_center: np.ndarray  # (T, 3), zeros where the pad has no contact
    pad_points: np.ndarray  # (P, 3)
    pad_row: np.ndarray  # (P,) int, row of the step of each pad contact
    pad_parts: tuple[str, ...]  # (P,)
    collision_row: np.ndarray  # (C,) int
    collision_geoms: tuple[tuple[str, str], ...]  # (C,) (robot geom, other geom)
    collision_positions: np.ndarray  # (C, 3)

    def __len__(self) -> int:
        return len(self.labels)

    def scan(self, t: int) -> ContactScan:
        """The recorded step ``t`` (a row) as a :class:`ContactScan`."""
        p = self.pad_row == t
        c = np.flatnonzero(self.collision_row == t)
        return ContactScan(
            float(self.pad_force_n[t]),
            self.pad_force_world[t].copy(),
            self.pad_center[t].copy(),
            self.pad_points[p],
            tuple(x for x, keep in zip(self.pad_parts, p.tolist(), strict=True) if keep),
            tuple(
                (*self.collision_geoms[i], self.collision_positions[i].copy()) for i in c.tolist()
            ),
        )


@dataclass(frozen=True)
class _Tables:
    """Per-cell lookups, computed once: what a contact between geoms (i, j) is, and names."""

    pair: np.ndarray  # (ngeom, ngeom) int8: NONE, PAD2 / PAD1 (pad is geom2 / geom1), COL1 / COL2
    geom_name: np.ndarray  # (ngeom,) object
    part: np.ndarray  # (ngeom,) object, workpiece part name ("" elsewhere)


NONE, PAD2, PAD1, COL1, COL2 = 0, 1, 2, 3, 4  # COL1: geom1 is the robot's


def _tables(cell: WorkCell) -> _Tables:
    if "contact_tables" not in cell.cache:
        m = cell.model
        cls = np.full(m.ngeom, ENV, dtype=np.int8)
        cls[list(cell.ids.workpiece_geoms)] = WORKPIECE
        cls[list(cell.ids.robot_geoms)] = ROBOT
        cls[cell.ids.pad_geom] = PAD
        c1, c2 = cls[:, None], cls[None, :]
        pair = np.full((m.ngeom, m.ngeom), NONE, dtype=np.int8)
        # Pad on workpiece; every other robot × environment contact is a collision
        # (link–table, link–workpiece, pad–table).
        pad_wp = ((c1 == PAD) & (c2 == WORKPIECE)) | ((c2 == PAD) & (c1 == WORKPIECE))
        robot1, robot2 = c1 >= ROBOT, c2 >= ROBOT
        col = (robot1 != robot2) & ~pad_wp
        pair[pad_wp & (c2 == PAD)] = PAD2
        pair[pad_wp & (c1 == PAD)] = PAD1
        pair[col & robot1] = COL1
        pair[col & robot2] = COL2
        names = np.array([_name(m, g) for g in range(m.ngeom)], dtype=object)
        part = np.full(m.ngeom, "", dtype=object)
        for g, name in cell.ids.workpiece_geoms.items():
            part[g] = name
        cell.cache["contact_tables"] = _Tables(pair, names, part)
    out: _Tables = cell.cache["contact_tables"]
    return out


def _name(m: mujoco.MjModel, g: int) -> str:
    return mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_GEOM, g) or f"geom{g}"


class ContactRecorder:
    """Copies the raw contacts of the steps it is called on; :meth:`log` classifies them.

    One :meth:`record` copies each contact field once and the contacts' constraint forces: with
    elliptic cones (the cell's option) a contact's three constraint rows are its force in the
    contact frame (normal, tangent 1, tangent 2), which is what ``mj_contactForce`` returns.
    """

    def __init__(self, cell: WorkCell) -> None:
        self.cell = cell
        self._labels: list[int] = []
        # Per recorded step with contacts: (row, geom, pos, frame, efc_address, efc_force).
        self._raw: list[tuple[int, np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]] = []

    def record(self, label: int) -> None:
        """Record the current step's contacts under ``label`` (e.g. the control tick)."""
        d = self.cell.data
        self._labels.append(label)
        if d.ncon == 0:
            return
        c = d.contact
        # The fields are views into MjData's buffers (overwritten by the next step): copies.
        # The constraint forces are copied whole; each contact's rows are picked in log().
        self._raw.append(
            (
                len(self._labels) - 1,
                c.geom.copy(),
                c.pos.copy(),
                c.frame.copy(),
                c.efc_address.copy(),
                d.efc_force.copy(),
            )
        )

    def log(self) -> ContactLog:
        """Classify everything recorded so far."""
        labels = np.asarray(self._labels, dtype=int)
        if not self._raw:
            z3 = np.zeros((0, 3))
            return _classify(
                self.cell,
                labels,
                np.zeros(0, int),
                np.zeros((0, 2), int),
                z3,
                np.zeros((0, 9)),
                z3,
                np.zeros(0, int),
            )
        steps, geoms, poss, frames, adrs, efcs = zip(*self._raw, strict=True)
        counts = [len(g) for g in geoms]
        row = np.repeat(np.asarray(steps), counts)
        adr = np.concatenate(adrs)
        # Each step's efc rows sit after the previous steps' in the concatenated forces.
        start = np.cumsum([0] + [len(f) for f in efcs[:-1]])
        efc = np.concatenate(efcs)
        ok = adr >= 0
        at = np.where(ok, np.repeat(start, counts) + adr, 0)[:, None] + _ROWS
        force = efc[at] if len(efc) else np.zeros((len(adr), 3))
        return _classify(
            self.cell,
            labels,
            row,
            np.concatenate(geoms),
            np.concatenate(poss),
            np.concatenate(frames),
            force,
            adr,
        )


def _classify(
    cell: WorkCell,
    labels: np.ndarray,
    row: np.ndarray,
    geom: np.ndarray,
    pos: np.ndarray,
    frame: np.ndarray,
    force: np.ndarray,
    adr: np.ndarray,
) -> ContactLog:
    """Pad on workpiece (with force); every other robot × environment contact is a collision
    (link–table, link–workpiece, pad–table). Rows are contacts of many steps (``row``,
    ascending)."""
    T = len(labels)
    tab = _tables(cell)
    kind = tab.pair[geom[:, 0], geom[:, 1]]
    # Pad contacts with a constraint (adr >= 0) that pushes (normal force > 0).
    keep = np.flatnonzero(((kind == PAD2) | (kind == PAD1)) & (adr >= 0) & (force[:, 0] > 0.0))
    cf, r, pts = force[keep], row[keep], pos[keep]
    # Contact frame rows: normal (geom1 → geom2), two tangents; the force acts on geom2 along
    # +frame and on geom1 along −frame.
    f = np.matmul(cf[:, None, :], frame[keep].reshape(-1, 3, 3))[:, 0]
    pad1 = kind[keep] == PAD1
    f[pad1] *= -1.0
    # Per-step sums of [normal force, net force (3), force-weighted position (3)]: the rows
    # are in step order, so one reduceat over the steps' first rows does them all.
    sums = np.zeros((T, 7))
    if len(keep):
        w = np.empty((len(keep), 7))
        w[:, 0] = cf[:, 0]
        w[:, 1:4] = f
        w[:, 4:] = cf[:, :1] * pts
        steps, first = np.unique(r, return_index=True)
        sums[steps] = np.add.reduceat(w, first, axis=0)
    total = sums[:, 0]
    has = total > 0.0
    center = np.zeros((T, 3))
    center[has] = sums[has, 4:] / total[has, None]
    other = np.where(pad1, geom[keep, 1], geom[keep, 0])
    ci = np.flatnonzero((kind == COL1) | (kind == COL2))
    c1 = kind[ci] == COL1
    robot_g = np.where(c1, geom[ci, 0], geom[ci, 1])
    env_g = np.where(c1, geom[ci, 1], geom[ci, 0])
    return ContactLog(
        labels=labels,
        pad_force_n=total,
        pad_force_world=sums[:, 1:4],
        pad_center=center,
        pad_points=pts,
        pad_row=r,
        pad_parts=tuple(tab.part[other].tolist()),
        collision_row=row[ci],
        collision_geoms=tuple(
            zip(tab.geom_name[robot_g].tolist(), tab.geom_name[env_g].tolist(), strict=True)
        ),
        collision_positions=pos[ci],
    )


def scan_contacts(cell: WorkCell) -> ContactScan:
    """Classify the current contacts: pad on workpiece (with force), everything else robot ×
    environment is a collision (link–table, link–workpiece, pad–table)."""
    rec = ContactRecorder(cell)
    rec.record(0)
    log = rec.log()  # one step: every pad contact and collision is of row 0
    return ContactScan(
        float(log.pad_force_n[0]),
        log.pad_force_world[0].copy(),
        log.pad_center[0].copy(),
        log.pad_points,
        log.pad_parts,
        tuple(
            (r, o, p)
            for (r, o), p in zip(log.collision_geoms, log.collision_positions, strict=True)
        ),
    )
