"""Score tidy questionnaire responses into tidy scores.

Input: ``participant, condition, questionnaire, item, value`` (+ optional ``order_position``),
one row per answered item. Output: ``participant, condition, measure, value`` (+
``order_position``). Every bad answer raises a specific `QuestionnaireError`; nothing is
dropped silently and the input is never mutated.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping, Sequence
from itertools import combinations

import numpy as np
import pandas as pd

from analysis.errors import DataError, QuestionnaireError
from analysis.questionnaires import (
    DuplicateAnswerError,
    MissingItemError,
    NonNumericValueError,
    OutOfRangeError,
    Questionnaire,
    QuestionnaireRegistry,
    UnknownItemError,
    UnknownQuestionnaireError,
    WeightsError,
    builtin_registry,
)

RESPONSE_COLUMNS: tuple[str, ...] = ("participant", "condition", "questionnaire", "item", "value")
SCORE_COLUMNS: tuple[str, ...] = ("participant", "condition", "measure", "value")
KEYS = ["participant", "condition"]


def _item_names(items: pd.Series) -> pd.Series:
    """Item names as strings; integral numbers (a CSV of only QUESI/UEQ items) become '1'…"""
    if pd.api.types.is_numeric_dtype(items):
        vals = items.to_numpy(dtype=float)
        if np.all(np.isfinite(vals)) and np.all(vals == np.round(vals)):
            return pd.Series(vals.astype(np.int64).astype(str), index=items.index)
    return items.astype(str)


def _first(frame: pd.DataFrame, mask: np.ndarray) -> pd.Series:
    return frame.loc[np.asarray(mask)].iloc[0]


def validate_responses(
    responses: pd.DataFrame, *, registry: QuestionnaireRegistry | None = None
) -> pd.DataFrame:
    """Check tidy responses and return a clean copy (``value`` float, ``item`` str).

    Raises, naming participant, condition, questionnaire and item: `UnknownQuestionnaireError`,
    `UnknownItemError`, `NonNumericValueError`, `MissingItemError` (empty value, or an item of
    an answered questionnaire absent), `DuplicateAnswerError`, `OutOfRangeError` (outside the
    range or off the step), `WeightsError` (weights not summing as defined, or weights without
    the ratings they weight); `DataError` for missing columns or an inconsistent
    ``order_position``.
    """
    reg = builtin_registry() if registry is None else registry
    reg.check_weights()
    if not isinstance(responses, pd.DataFrame):
        raise DataError(f"responses must be a pandas DataFrame; got {type(responses).__name__}")
    missing_cols = [c for c in RESPONSE_COLUMNS if c not in responses.columns]
    if missing_cols:
        raise DataError(
            f"responses lack the columns {missing_cols}; got {list(responses.columns)}; "
            f"required: {', '.join(RESPONSE_COLUMNS)} (+ optional order_position)"
        )
    cols = [*RESPONSE_COLUMNS] + (["order_position"] if "order_position" in responses else [])
    df = responses.loc[:, cols].copy()
    if df.empty:
        raise DataError("responses are empty; need at least one answered item")
    for c in ("participant", "condition"):
        blank = df[c].isna().to_numpy() | (df[c].astype(str).str.strip() == "").to_numpy()
        if blank.any():
            row = _first(df, blank)
            raise DataError(f"empty {c} in the responses row {row.to_dict()}")
    df["questionnaire"] = df["questionnaire"].astype(str)
    df["item"] = _item_names(df["item"])

    known = reg.names()
    unknown_q = ~df["questionnaire"].isin(known)
    if unknown_q.any():
        row = _first(df, unknown_q.to_numpy())
        raise UnknownQuestionnaireError(
            row["questionnaire"],
            known,
            context=f"participant {row['participant']!r}, condition {row['condition']!r}",
        )
    for qname, group in df.groupby("questionnaire", sort=False):
        d = reg.get(str(qname))
        bad = ~group["item"].isin(d.items)
        if bad.any():
            row = _first(group, bad.to_numpy())
            raise UnknownItemError(
                row["participant"], row["condition"], d.name, row["item"], d.items
            )

    raw = df["value"]
    numeric = pd.to_numeric(raw, errors="coerce")
    if pd.api.types.is_bool_dtype(raw):
        numeric = pd.Series(np.nan, index=raw.index)
    empty = raw.isna().to_numpy() | (raw.astype(str).str.strip() == "").to_numpy()
    if empty.any():
        row = _first(df, empty)
        raise MissingItemError(
            row["participant"], row["condition"], row["questionnaire"], (row["item"],)
        )
    bad_num = numeric.isna().to_numpy() | ~np.isfinite(numeric.to_numpy(dtype=float))
    if bad_num.any():
        row = _first(df, bad_num)
        raise NonNumericValueError(
            row["participant"], row["condition"], row["questionnaire"], row["item"], row["value"]
        )
    df["value"] = numeric.astype(float)

    dup = df.duplicated(["participant", "condition", "questionnaire", "item"], keep=False)
    if dup.any():
        row = _first(df, dup.to_numpy())
        same = (
            (df["participant"] == row["participant"])
            & (df["condition"] == row["condition"])
            & (df["questionnaire"] == row["questionnaire"])
            & (df["item"] == row["item"])
        )
        raise DuplicateAnswerError(
            row["participant"],
            row["condition"],
            row["questionnaire"],
            row["item"],
            tuple(responses.loc[same, "value"]),
        )

    for qname, group in df.groupby("questionnaire", sort=False):
        d = reg.get(str(qname))
        v = group["value"].to_numpy()
        ticks = (v - d.min_value) / d.step
        off = (
            (v < d.min_value - 1e-9)
            | (v > d.max_value + 1e-9)
            | (np.abs(ticks - np.round(ticks)) > 1e-6)
        )
        if off.any():
            row = _first(group, off)
            raise OutOfRangeError(
                row["participant"],
                row["condition"],
                d.name,
                row["item"],
                float(row["value"]),
                d.accepted,
            )
        counts = group.groupby(KEYS, sort=False)["item"].nunique()
        short = counts[counts < len(d.items)]
        if len(short):
            p, c = short.index[0]
            given = set(group.loc[(group["participant"] == p) & (group["condition"] == c), "item"])
            raise MissingItemError(p, c, d.name, tuple(i for i in d.items if i not in given))
        if d.kind == "weights":
            assert d.weights_sum is not None  # guaranteed by Questionnaire.__post_init__
            sums = group.groupby(KEYS, sort=False)["value"].sum()
            off_sum = sums[np.abs(sums - d.weights_sum) > 1e-9]
            if len(off_sum):
                p, c = off_sum.index[0]
                raise WeightsError(
                    p, c, d.name, f"weights sum to {off_sum.iloc[0]:g}, not {d.weights_sum:g}"
                )
            rated = [r for r in reg if r.weights == d.name]
            have = df.loc[df["questionnaire"].isin([r.name for r in rated]), KEYS]
            have_keys = set(map(tuple, have.drop_duplicates().to_numpy().tolist()))
            for p, c in sums.index:
                if (p, c) not in have_keys:
                    raise WeightsError(
                        p,
                        c,
                        d.name,
                        f"weights given without the ratings they weight "
                        f"({', '.join(r.name for r in rated) or 'none registered'})",
                    )

    if "order_position" in df:
        n_pos = df.groupby(KEYS, sort=False)["order_position"].nunique(dropna=False)
        bad_pos = n_pos[n_pos > 1]
        if len(bad_pos):
            p, c = bad_pos.index[0]
            raise DataError(
                f"order_position differs between rows of participant {p!r}, condition {c!r}; "
                "accepted: one position per participant and condition"
            )
    return df.reset_index(drop=True)


def item_matrix(clean: pd.DataFrame, definition: Questionnaire) -> tuple[pd.DataFrame, np.ndarray]:
    """Wide raw answers of one questionnaire from validated responses: the (participant,
    condition) keys (n rows) and an (n, k) float array, columns in `definition.items` order."""
    sub = clean.loc[clean["questionnaire"] == definition.name]
    wide = sub.pivot(index=KEYS, columns="item", values="value")
    wide = wide.reindex(columns=list(definition.items))
    keys = wide.index.to_frame(index=False)
    return keys, wide.to_numpy(dtype=float)


def recode(definition: Questionnaire, raw: np.ndarray) -> np.ndarray:
    """Recode raw answers (n, k), columns in item order: ``center`` → x − c (reversed c − x);
    ``none`` → x (reversed min + max − x)."""
    x = np.asarray(raw, dtype=float)
    rev = np.array([i in definition.reversed_items for i in definition.items])
    if definition.recode == "center":
        assert definition.center is not None  # guaranteed by Questionnaire.__post_init__
        return np.where(rev, definition.center - x, x - definition.center)
    return np.where(rev, definition.min_value + definition.max_value - x, x)


def _score_one(
    clean: pd.DataFrame, d: Questionnaire, reg: QuestionnaireRegistry
) -> list[pd.DataFrame]:
    keys, raw = item_matrix(clean, d)
    x = recode(d, raw)
    cols: dict[str, np.ndarray] = {}
    if d.overall:
        cols[f"{d.prefix}_overall"] = x.mean(axis=1)
    if d.weights is not None:
        w_def = reg.get(d.weights)
        if (clean["questionnaire"] == w_def.name).any():
            w_keys, w = item_matrix(clean, w_def)
            # weights are in the weights questionnaire's item order: align to ours
            w = w[:, [w_def.items.index(i) for i in d.items]]
            assert w_def.weights_sum is not None
            merged = keys.merge(w_keys.assign(_row=np.arange(len(w_keys))), on=KEYS, how="left")
            has = merged["_row"].notna().to_numpy()
            rows = merged["_row"].fillna(0).to_numpy(dtype=int)
            weighted = (w[rows] * raw).sum(axis=1) / w_def.weights_sum
            cols[f"{d.prefix}_weighted"] = np.where(has, weighted, np.nan)
    for s in d.subscales:
        idx = [d.items.index(i) for i in s.items]
        cols[f"{d.prefix}_{s.name}"] = x[:, idx].mean(axis=1)
    out = []
    for measure, values in cols.items():
        frame = keys.copy()
        frame["measure"] = measure
        frame["value"] = values
        out.append(frame.loc[~np.isnan(values)])
    return out


def score_responses(
    responses: pd.DataFrame, *, registry: QuestionnaireRegistry | None = None
) -> pd.DataFrame:
    """Tidy scores ``participant, condition, measure, value`` (+ ``order_position``).

    Per questionnaire: ``{prefix}_overall`` (mean of the recoded items; raw NASA-TLX),
    ``{prefix}_weighted`` (Σ weight × rating / weights_sum, where weights were given), and
    one measure per subscale (mean of its recoded items). Rows come in registry order, then
    participant and condition order of first appearance.
    """
    reg = builtin_registry() if registry is None else registry
    clean = validate_responses(responses, registry=reg)
    present = set(clean["questionnaire"])
    parts: list[pd.DataFrame] = []
    for d in reg:
        if d.name in present and d.kind == "rating":
            parts.extend(_score_one(clean, d, reg))
    if not parts:
        raise DataError(
            "responses hold only weights questionnaires; nothing to score "
            f"(present: {', '.join(sorted(present))})"
        )
    scores = pd.concat(parts, ignore_index=True)
    if "order_position" in clean:
        pos = clean.drop_duplicates(KEYS)[[*KEYS, "order_position"]]
        scores = scores.merge(pos, on=KEYS, how="left")
    return scores.reset_index(drop=True)


def measure_catalog(
    registry: QuestionnaireRegistry | None = None, *, measures: Iterable[str] | None = None
) -> pd.DataFrame:
    """``measure, questionnaire, role, label, n_items`` for every measure the registry can
    emit (or just `measures`, in registry order); ``n_items`` = 1 marks a single (ordinal)
    item."""
    reg = builtin_registry() if registry is None else registry
    rows = []
    for d in reg:
        sizes = {f"{d.prefix}_{s.name}": len(s.items) for s in d.subscales}
        for m, role, label in d.measures():
            rows.append(
                {
                    "measure": m,
                    "questionnaire": d.name,
                    "role": role,
                    "label": label,
                    "n_items": sizes.get(m, len(d.items)),
                }
            )
    cat = pd.DataFrame(rows, columns=["measure", "questionnaire", "role", "label", "n_items"])
    if measures is not None:
        wanted = set(measures)
        cat = cat.loc[cat["measure"].isin(wanted)].reset_index(drop=True)
    return cat


def tlx_weights_from_comparisons(
    choices: Mapping[tuple[str, str], str],
    *,
    items: Sequence[str] = (
        "mental",
        "physical",
        "temporal",
        "performance",
        "effort",
        "frustration",
    ),
) -> dict[str, int]:
    """NASA-TLX weights from the 15 pairwise comparisons: ``{(a, b): chosen}`` for every
    unordered pair of the six subscales → how often each was chosen (0–5, sum 15), the
    values of the ``tlx_weights`` questionnaire."""
    names = tuple(items)
    expected = {frozenset(p) for p in combinations(names, 2)}
    seen: set[frozenset[str]] = set()
    counts = dict.fromkeys(names, 0)
    for pair, chosen in choices.items():
        key = frozenset(pair)
        if len(pair) != 2 or key not in expected:
            raise QuestionnaireError(
                f"TLX comparison {pair!r} is not a pair of distinct subscales; subscales: "
                f"{', '.join(names)}"
            )
        if key in seen:
            raise QuestionnaireError(f"TLX comparison {tuple(sorted(pair))!r} is given twice")
        if chosen not in pair:
            raise QuestionnaireError(
                f"TLX comparison {pair!r}: the choice {chosen!r} is not one of the pair"
            )
        seen.add(key)
        counts[chosen] += 1
    missing = sorted(tuple(sorted(p)) for p in expected - seen)
    if missing:
        raise QuestionnaireError(
            f"{len(missing)} of the 15 TLX comparisons are missing, e.g. {missing[0]!r}"
        )
    return counts
