"""Condition orders per participant: Williams designs, cyclic Latin squares, seeded random.

A Williams design (Williams 1949) is a Latin square in which every condition follows every
other exactly once (first-order carry-over balanced); an odd number of conditions needs two
squares, the second the mirror of the first. Participant ids are pseudonymous: ``P01`` …
"""

from __future__ import annotations

import re
import warnings
from collections.abc import Sequence
from typing import Literal

import numpy as np

from workpieces import as_rng

__all__ = [
    "PARTICIPANT_ID_PATTERN",
    "CounterbalanceError",
    "CounterbalanceWarning",
    "assign_orders",
    "is_participant_id",
    "latin_square",
    "participant_ids",
    "williams",
]

#: a participant id: a letter, then up to 31 letters, digits, '_' or '-' (no path characters)
PARTICIPANT_ID_PATTERN = r"^[A-Za-z][A-Za-z0-9_-]{0,31}$"

Design = Literal["williams", "latin", "random"]
DESIGNS: tuple[str, ...] = ("williams", "latin", "random")


class CounterbalanceError(ValueError):
    """Conditions or a design that cannot be counterbalanced."""


class CounterbalanceWarning(UserWarning):
    """The number of participants does not complete the design's sequences."""


def _names(conditions: Sequence[str]) -> list[str]:
    names = [str(c) for c in conditions]
    if isinstance(conditions, str) or len(names) < 2:
        raise CounterbalanceError(
            f"conditions must be a list of at least 2 names; got {conditions!r}"
        )
    dup = sorted({c for c in names if names.count(c) > 1})
    if dup:
        raise CounterbalanceError(f"conditions must be distinct; repeated: {', '.join(dup)}")
    return names


def latin_square(conditions: Sequence[str]) -> list[list[str]]:
    """The cyclic Latin square: row i is the conditions shifted by i (each once per position)."""
    names = _names(conditions)
    n = len(names)
    return [[names[(i + j) % n] for j in range(n)] for i in range(n)]


def williams(conditions: Sequence[str]) -> list[list[str]]:
    """The Williams design: n rows for an even n, 2n for an odd n (the square and its mirror).

    First row 0, 1, n-1, 2, n-2, …; row i adds i modulo n. Each condition appears once per
    position in every square, and each ordered pair of distinct conditions is adjacent exactly
    once (even n) or twice (odd n, over both squares)."""
    names = _names(conditions)
    n = len(names)
    first = [0]
    lo, hi = 1, n - 1
    for k in range(1, n):
        if k % 2:
            first.append(lo)
            lo += 1
        else:
            first.append(hi)
            hi -= 1
    rows = [[names[(s + i) % n] for s in first] for i in range(n)]
    if n % 2:
        rows += [row[::-1] for row in rows]
    return rows


def participant_ids(n: int) -> list[str]:
    """``P01`` … ``PNN`` (zero-padded to at least two digits)."""
    if isinstance(n, bool) or not isinstance(n, int | np.integer) or n < 1:
        raise CounterbalanceError(f"the number of participants must be an integer >= 1; got {n!r}")
    width = max(2, len(str(int(n))))
    return [f"P{i:0{width}d}" for i in range(1, int(n) + 1)]


def assign_orders(
    conditions: Sequence[str],
    n_participants: int,
    design: Design = "williams",
    seed: int = 0,
) -> dict[str, list[str]]:
    """Participant id -> condition order, reproducible from `seed`.

    ``williams``/``latin``: the design's sequences in a seeded random order, participant i
    taking sequence i modulo their number (a `CounterbalanceWarning` when `n_participants` is
    not a multiple of it: some sequences are then used once more than others). ``random``: an
    independent seeded permutation per participant."""
    names = _names(conditions)
    ids = participant_ids(n_participants)
    rng = as_rng(seed, error=CounterbalanceError)
    if design == "random":
        return {pid: [names[j] for j in rng.permutation(len(names))] for pid in ids}
    if design not in DESIGNS:
        raise CounterbalanceError(f"unknown design {design!r}; accepted: {', '.join(DESIGNS)}")
    rows = williams(names) if design == "williams" else latin_square(names)
    rows = [rows[j] for j in rng.permutation(len(rows))]
    if len(ids) % len(rows):
        warnings.warn(
            CounterbalanceWarning(
                f"{len(ids)} participants do not complete the {design} design of {len(names)} "
                f"conditions ({len(rows)} sequences): use a multiple of {len(rows)} to balance "
                "the orders"
            ),
            stacklevel=2,
        )
    return {pid: list(rows[i % len(rows)]) for i, pid in enumerate(ids)}


def is_participant_id(value: object) -> bool:
    """Whether `value` is a string matching `PARTICIPANT_ID_PATTERN`."""
    return isinstance(value, str) and re.fullmatch(PARTICIPANT_ID_PATTERN, value) is not None
