"""Counterbalancing: Latin properties, Williams carry-over balance, seeded assignment."""

from __future__ import annotations

import re
import warnings
from collections import Counter
from itertools import pairwise, permutations

import pytest

from study import (
    PARTICIPANT_ID_PATTERN,
    CounterbalanceError,
    CounterbalanceWarning,
    assign_orders,
    latin_square,
    participant_ids,
    williams,
)

SIZES = range(3, 9)


def _conditions(n: int) -> list[str]:
    return [f"C{i}" for i in range(n)]


def _each_once_per_position(rows: list[list[str]], conditions: list[str]) -> bool:
    return all(sorted(row) == sorted(conditions) for row in rows) and all(
        sorted(col) == sorted(conditions) for col in zip(*rows)
    )


def _adjacent_pairs(rows: list[list[str]]) -> Counter[tuple[str, str]]:
    return Counter((a, b) for row in rows for a, b in pairwise(row))


@pytest.mark.parametrize("n", SIZES)
def test_the_latin_square_has_each_condition_once_per_row_and_position(n: int) -> None:
    conds = _conditions(n)
    rows = latin_square(conds)
    assert len(rows) == n
    assert _each_once_per_position(rows, conds)
    assert rows[0] == conds  # cyclic: the first row is the given order


@pytest.mark.parametrize("n", SIZES)
def test_williams_balances_first_order_carry_over(n: int) -> None:
    conds = _conditions(n)
    rows = williams(conds)
    assert len(rows) == (n if n % 2 == 0 else 2 * n)
    squares = [rows] if n % 2 == 0 else [rows[:n], rows[n:]]
    for square in squares:
        assert _each_once_per_position(square, conds)
    pairs = _adjacent_pairs(rows)
    expected = 1 if n % 2 == 0 else 2
    assert set(pairs) == set(permutations(conds, 2))  # every ordered pair occurs ...
    assert set(pairs.values()) == {expected}  # ... equally often


def test_the_cyclic_square_is_not_carry_over_balanced() -> None:
    """The check above can fail: a cyclic square repeats its pairs."""
    pairs = _adjacent_pairs(latin_square(_conditions(4)))
    assert set(pairs) != set(permutations(_conditions(4), 2))


@pytest.mark.parametrize("design", ["williams", "latin", "random"])
def test_assignment_is_reproducible_by_seed(design: str) -> None:
    conds = _conditions(4)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", CounterbalanceWarning)
        a = assign_orders(conds, 12, design, seed=3)  # type: ignore[arg-type]
        b = assign_orders(conds, 12, design, seed=3)  # type: ignore[arg-type]
        others = [assign_orders(conds, 12, design, seed=s) for s in range(4, 9)]  # type: ignore[arg-type]
    assert a == b
    assert any(o != a for o in others)
    assert list(a) == participant_ids(12)
    assert all(sorted(order) == conds for order in a.values())


@pytest.mark.parametrize("n", SIZES)
def test_a_complete_williams_assignment_uses_every_sequence_equally(n: int) -> None:
    conds = _conditions(n)
    n_seq = len(williams(conds))
    orders = assign_orders(conds, 2 * n_seq, "williams", seed=1)
    used = Counter(tuple(o) for o in orders.values())
    assert set(used) == {tuple(r) for r in williams(conds)}
    assert set(used.values()) == {2}
    # the positions stay balanced over the participants
    for position in range(n):
        assert Counter(o[position] for o in orders.values()) == Counter(
            dict.fromkeys(conds, 2 * n_seq // n)
        )


def test_an_incomplete_design_warns_with_the_multiple_to_use() -> None:
    with pytest.warns(CounterbalanceWarning, match="use a multiple of 10"):
        assign_orders(_conditions(5), 12, "williams")
    with pytest.warns(CounterbalanceWarning, match="use a multiple of 4"):
        assign_orders(_conditions(4), 6, "latin")


def test_a_complete_design_does_not_warn() -> None:
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        assign_orders(_conditions(5), 20, "williams")
        assign_orders(_conditions(5), 7, "random")


def test_random_design_gives_independent_permutations() -> None:
    orders = assign_orders(_conditions(3), 60, "random", seed=0)
    counts = Counter(tuple(o) for o in orders.values())
    assert len(counts) == 6  # all 3! orders occur among 60 draws


@pytest.mark.parametrize(
    ("args", "fragment"),
    [
        ((["A"], 4), "at least 2 names"),
        (("ABC", 4), "at least 2 names"),
        ((["A", "B", "A"], 4), "repeated: A"),
        ((["A", "B"], 0), "integer >= 1"),
        ((["A", "B"], 2.5), "integer >= 1"),
    ],
)
def test_bad_input_is_refused(args: tuple, fragment: str) -> None:
    with pytest.raises(CounterbalanceError, match=fragment):
        assign_orders(*args)


def test_an_unknown_design_is_refused() -> None:
    with pytest.raises(CounterbalanceError, match="accepted: williams, latin, random"):
        assign_orders(["A", "B"], 2, "greco")  # type: ignore[arg-type]


def test_participant_ids_match_the_documented_pattern() -> None:
    assert participant_ids(3) == ["P01", "P02", "P03"]
    assert participant_ids(120)[-1] == "P120" and participant_ids(120)[0] == "P001"
    for pid in participant_ids(120):
        assert re.fullmatch(PARTICIPANT_ID_PATTERN, pid)
    for bad in ["", "1P", "P/01", "../x", "P 1", "x" * 33]:
        assert not re.fullmatch(PARTICIPANT_ID_PATTERN, bad)


@pytest.mark.parametrize("seed", [-1, 2.0, True])
def test_a_seed_that_is_not_one_is_refused(seed: object) -> None:
    with pytest.raises(
        CounterbalanceError, match=r"^seed must be an int >= 0 or a numpy Generator"
    ):
        assign_orders(_conditions(4), 8, "williams", seed=seed)  # type: ignore[arg-type]
