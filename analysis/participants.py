"""The participants table (pseudonymous id, simulated flag, demographics) and the report's
participants paragraph, as the paper writes it: N, gender counts, age mean ± SD and range, and
how many had robotics and sanding experience."""

from __future__ import annotations

from collections.abc import Hashable, Iterable

import numpy as np
import pandas as pd

from analysis.errors import DataError

__all__ = [
    "DEMOGRAPHIC_COLUMNS",
    "PARTICIPANT_COLUMNS",
    "participants_paragraph",
    "simulated_note",
    "validate_participants",
]

#: Every column the participants table may have; only ``participant`` is required.
PARTICIPANT_COLUMNS: tuple[str, ...] = (
    "participant",
    "simulated",
    "age",
    "gender",
    "robotics_experience",
    "sanding_experience",
)
DEMOGRAPHIC_COLUMNS: tuple[str, ...] = PARTICIPANT_COLUMNS[2:]
_EXPERIENCE = {"robotics_experience": "robotics", "sanding_experience": "sanding"}
_TRUE = {"true", "yes", "y", "1"}
_FALSE = {"false", "no", "n", "0"}
_WORDS = ("none", "one", "two", "three", "four", "five", "six", "seven", "eight", "nine")


def _missing(v: object) -> bool:
    return (
        v is None
        or (isinstance(v, float) and np.isnan(v))
        or (isinstance(v, str) and not v.strip())
    )


def _as_bool(v: object) -> bool | None:
    """True/False for a bool-like value (bool, 0/1, true/false, yes/no), None otherwise."""
    if isinstance(v, bool | np.bool_):
        return bool(v)
    if isinstance(v, int | float | np.integer | np.floating) and v in (0, 1):
        return bool(v)
    if isinstance(v, str):
        t = v.strip().lower()
        if t in _TRUE:
            return True
        if t in _FALSE:
            return False
    return None


def validate_participants(participants: pd.DataFrame) -> pd.DataFrame:
    """Check a participants table and return a clean copy with the columns of
    `PARTICIPANT_COLUMNS` that it has (others are ignored): ``participant`` text, unique and
    non-empty; ``simulated`` bool (true/false, yes/no, 1/0); ``age`` a positive number or
    missing; ``gender`` text or missing; each experience column bool-like (then counted as
    yes/no) or text levels (counted per level), missing allowed."""
    if not isinstance(participants, pd.DataFrame):
        raise DataError(
            f"participants must be a pandas DataFrame; got {type(participants).__name__}"
        )
    if "participant" not in participants.columns:
        raise DataError(
            f"the participants table has no 'participant' column; got "
            f"{list(participants.columns)}; columns: {', '.join(PARTICIPANT_COLUMNS)}"
        )
    df = participants.loc[:, [c for c in PARTICIPANT_COLUMNS if c in participants.columns]].copy()
    df = df.reset_index(drop=True)
    for i, pid in enumerate(df["participant"]):
        if _missing(pid):
            raise DataError(f"the participants table has an empty participant id in row {i}")
    dup = df["participant"].duplicated(keep=False)
    if dup.any():
        ids = list(dict.fromkeys(df.loc[dup, "participant"]))
        raise DataError(f"participant ids {ids} appear more than once in the participants table")
    if "simulated" in df:
        flags = []
        for pid, v in zip(df["participant"], df["simulated"]):
            b = _as_bool(v)
            if b is None:
                raise DataError(
                    f"participant {pid!r}: simulated = {v!r} is not a yes/no value; "
                    "accepted: true/false, yes/no, 1/0"
                )
            flags.append(b)
        df["simulated"] = pd.Series(flags, index=df.index, dtype=bool)
    if "age" in df:
        ages = []
        for pid, v in zip(df["participant"], df["age"]):
            if _missing(v):
                ages.append(np.nan)
                continue
            a = pd.to_numeric(pd.Series([v]), errors="coerce").iloc[0]
            if not (np.isfinite(a) and 0 < a < 150):
                raise DataError(
                    f"participant {pid!r}: age {v!r} is not a number of years in (0, 150); "
                    "leave it empty when not given"
                )
            ages.append(float(a))
        df["age"] = pd.Series(ages, index=df.index, dtype=float)
    for col in ("gender", *_EXPERIENCE):
        if col in df:
            df[col] = df[col].astype(object).where(~df[col].map(_missing), None)
    return df


def simulated_note(participants: pd.DataFrame | None, analysed: Iterable[Hashable]) -> str:
    """The plain statement that the data are simulated, or "" when no analysed participant
    is flagged simulated in the (validated) table."""
    if participants is None or "simulated" not in participants:
        return ""
    ids = list(dict.fromkeys(analysed))
    flags = dict(zip(participants["participant"], participants["simulated"]))
    n_sim = sum(bool(flags.get(p, False)) for p in ids)
    if n_sim == 0:
        return ""
    who = "All" if n_sim == len(ids) else f"{n_sim} of the"
    return (
        f"SIMULATED DATA: {who} {len(ids)} analysed participants are simulated (answers and "
        "outcomes come from a behaviour and response model, not from people). Use these "
        "results for piloting and power planning only; they are not evidence."
    )


def _count(n: int) -> str:
    """A count in words up to nine (as the paper writes them), else digits."""
    return _WORDS[n] if 0 <= n < len(_WORDS) else str(n)


def _gender_part(known: pd.DataFrame) -> str:
    if "gender" not in known:
        return ""
    given = known["gender"].dropna().astype(str)
    counts = given.value_counts()
    order = sorted(counts.index, key=lambda g: (-counts[g], g))
    text = ", ".join(f"{counts[g]} {g}" for g in order)
    if len(given) < len(known):
        text += ("; " if text else "") + f"gender not given by {len(known) - len(given)}"
    return f" ({text})" if text else ""


def _age_part(known: pd.DataFrame) -> str:
    """``a mean age of 25.05 ± 3.56 years (SD; ranging from 19 to 35)``, or "" without ages."""
    if "age" not in known:
        return ""
    ages = known["age"].dropna().to_numpy(dtype=float)
    if ages.size == 0:
        return "no age given"
    if ages.size == 1:
        text = f"an age of {ages[0]:g} years"
    else:
        text = (
            f"a mean age of {ages.mean():.2f} ± {ages.std(ddof=1):.2f} years (SD; "
            f"ranging from {ages.min():g} to {ages.max():g})"
        )
    if ages.size < len(known):
        text += f", age not given by {len(known) - ages.size}"
    return text


def _experience_sentence(known: pd.DataFrame, col: str) -> str:
    field = _EXPERIENCE[col]
    values = known[col]
    given = values.dropna()
    unknown = len(values) - len(given)
    tail = f" ({field} experience not given by {unknown})" if unknown else ""
    flags = [_as_bool(v) for v in given]
    if all(f is not None for f in flags):
        yes = sum(bool(f) for f in flags)
        if yes == 0:
            return f"None had {field} experience{tail}."
        if yes == len(values):
            return f"All had {field} experience{tail}."
        noun = "participants" if yes != 1 else "participant"
        return f"{_count(yes).capitalize()} {noun} had {field} experience{tail}."
    counts = given.astype(str).value_counts()
    order = sorted(counts.index, key=lambda g: (-counts[g], g))
    levels = ", ".join(f"{g} {counts[g]}" for g in order)
    return f"{field.capitalize()} experience: {levels}{tail}."


def participants_paragraph(participants: pd.DataFrame | None, analysed: Iterable[Hashable]) -> str:
    """The participants paragraph for the analysed participant ids from a validated table:
    N, gender counts, age mean ± SD and range, experience; missing demographics are counted,
    analysed ids without a row and rows without data are named."""
    ids = list(dict.fromkeys(analysed))
    n = len(ids)
    if participants is None:
        return f"The analysis includes {n} participants (no participants table was given)."
    in_table = set(participants["participant"])
    known = participants.loc[participants["participant"].isin(set(ids))]
    known = known.set_index("participant").reindex([p for p in ids if p in in_table])
    age = _age_part(known) if len(known) else ""
    age = f" with {age}" if age else ""
    if len(known) == n:
        text = f"The study involved {n} participants{_gender_part(known)}{age}."
    elif len(known):
        text = (
            f"The study involved {n} participants. Demographics are given for {len(known)} "
            f"of them{_gender_part(known)}{age}."
        )
    else:
        text = f"The study involved {n} participants."
    parts = [text]
    if len(known):
        parts += [_experience_sentence(known, c) for c in _EXPERIENCE if c in known]
    no_row = [p for p in ids if p not in in_table]
    if no_row:
        parts.append(f"No row in the participants table for {', '.join(map(str, no_row))}.")
    unused = [p for p in participants["participant"] if p not in set(ids)]
    if unused:
        parts.append(
            "In the participants table but without data (not analysed): "
            f"{', '.join(map(str, unused))}."
        )
    return " ".join(parts)
