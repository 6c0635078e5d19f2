"""The one way a seed becomes a random source (scikit-learn's ``check_random_state``, for numpy
Generators): every package calls `as_rng` with its own error class.

    as_rng(7)            # a new Generator seeded with 7 (the same numbers on every call)
    as_rng(generator)    # that Generator itself: the caller's stream goes on
    as_rng(None, allow_none=True)   # fresh OS entropy: not reproducible, only where asked for
"""

from __future__ import annotations

import numpy as np

__all__ = ["Seed", "SeedError", "as_rng"]

Seed = int | np.random.Generator
"""What a seeded function takes: a non-negative int, or a Generator to draw from."""


class SeedError(ValueError):
    """A seed that is not a non-negative int or a numpy Generator (the default error of
    `as_rng` when the caller names no package error)."""


def as_rng(
    seed: int | np.integer | np.random.Generator | None,
    *,
    name: str = "seed",
    allow_none: bool = False,
    error: type[Exception] = SeedError,
) -> np.random.Generator:
    """A numpy Generator from ``seed``, or ``error(message)`` naming ``name`` and what it got.

    An int (or numpy integer) >= 0 seeds a new Generator (``numpy.random.default_rng``); a
    Generator is returned itself; None draws fresh OS entropy, and only with ``allow_none``
    (results are then not reproducible). Bools, floats, strings and negative ints are
    refused: ``True`` or ``2.5`` as a seed is a mistake, not a seed.
    """
    if isinstance(seed, np.random.Generator):
        return seed
    if seed is None and allow_none:
        return np.random.default_rng()
    accepted = (
        "an int >= 0, a numpy Generator or None"
        if allow_none
        else ("an int >= 0 or a numpy Generator")
    )
    if isinstance(seed, bool | np.bool_) or not isinstance(seed, int | np.integer):
        raise error(f"{name} must be {accepted}; got {seed!r} ({type(seed).__name__})")
    if seed < 0:
        raise error(f"{name} must be {accepted}; got {seed}")
    return np.random.default_rng(int(seed))
