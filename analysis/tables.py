"""Reading the tidy CSV tables the analysis takes (responses, outcomes, participants).

Everything is read as text (scoring converts values and reports bad ones with their location).
Id columns keep every string as written: a participant called ``NA`` or ``None`` is an id, not
a missing value, as pandas' default would make it. Other columns use pandas' usual missing
markers (empty, ``NA``, ``NaN``, …).
"""

from __future__ import annotations

from pathlib import Path

import pandas as pd

from analysis.errors import DataError

__all__ = ["ID_COLUMNS", "read_table"]

#: The id columns of each table: read verbatim, never turned into missing values.
ID_COLUMNS: dict[str, tuple[str, ...]] = {
    "responses": ("participant", "condition", "questionnaire", "item"),
    "outcomes": ("participant", "condition", "measure"),
    "participants": ("participant",),
    "final_responses": ("participant", "questionnaire", "item"),
}


def read_table(path: str | Path, what: str) -> pd.DataFrame:
    """The CSV at `path` as a table of text, `what` one of ``responses``, ``outcomes``,
    ``participants``: its id columns (`ID_COLUMNS`) verbatim, the others with missing values
    as NaN. Raises `DataError` for a missing or unreadable file."""
    if what not in ID_COLUMNS:
        raise DataError(f"unknown table kind {what!r}; accepted: {', '.join(ID_COLUMNS)}")
    p = Path(path)
    if not p.is_file():
        raise DataError(f"{what} file not found: {p}")
    try:
        verbatim = pd.read_csv(p, dtype=str, keep_default_na=False)
        with_na = pd.read_csv(p, dtype=str, keep_default_na=True)
    except (pd.errors.ParserError, UnicodeDecodeError, pd.errors.EmptyDataError) as exc:
        raise DataError(f"cannot read {what} CSV {p}: {exc}") from None
    ids = set(ID_COLUMNS[what])
    for col in verbatim.columns:
        if col not in ids:
            verbatim[col] = with_na[col]
    return verbatim
