"""Exports of a study store: tidy CSVs for `surfstudy analyze`, a wide CSV, events as JSON
lines, and a Psych-DS dataset (`study.psychds`).

Only done sessions are exported (an interrupted attempt stays in the store, marked aborted),
rows are sorted in plan order, floats are written with 10 significant digits, and nothing of
the export run (time, paths, session ids) is written: the same store content gives
byte-identical files. Every table carries a ``simulated`` column.
"""

from __future__ import annotations

import json
from pathlib import Path

import pandas as pd
import yaml

from study.store import Store

__all__ = ["EXPORT_FILES", "FLOAT_FORMAT", "export_study", "write_csv"]

#: the files `export_study` writes into its output directory (hypotheses.yaml when the protocol
#: states hypotheses; psychds/ holds the Psych-DS dataset)
EXPORT_FILES = (
    "responses.csv",
    "final_responses.csv",
    "outcomes.csv",
    "participants.csv",
    "wide.csv",
    "events.jsonl",
    "hypotheses.yaml",
    "protocol.yaml",
)
FLOAT_FORMAT = "%.10g"


def write_csv(df: pd.DataFrame, path: Path) -> Path:
    """A CSV in the export format: no index, '\\n' line ends, floats with 10 significant
    digits, empty cells for missing values."""
    path.parent.mkdir(parents=True, exist_ok=True)
    df.to_csv(path, index=False, lineterminator="\n", float_format=FLOAT_FORMAT, na_rep="")
    return path


def _flag(df: pd.DataFrame, simulated: dict[str, bool]) -> pd.DataFrame:
    return df.assign(simulated=[bool(simulated.get(p, False)) for p in df["participant"]])


def tables(store: Store) -> dict[str, pd.DataFrame]:
    """The exported tables by file stem: responses, final_responses (participant,
    questionnaire, item, value: the questionnaires asked once after all conditions; only the
    header when there are none), outcomes, participants, wide."""
    people = store.participants()
    simulated = dict(zip(people["participant"], people["simulated"]))
    responses = _flag(store.responses_table(), simulated)
    final = _flag(store.final_responses_table(), simulated)
    outcomes = _flag(store.outcomes_table(), simulated)
    return {
        "responses": responses,
        "final_responses": final,
        "outcomes": outcomes,
        "participants": people,
        "wide": _wide(store, people, responses, outcomes, final),
    }


def _wide(
    store: Store,
    people: pd.DataFrame,
    responses: pd.DataFrame,
    outcomes: pd.DataFrame,
    final: pd.DataFrame,
) -> pd.DataFrame:
    """One row per participant: demographics, then per condition (protocol order) its
    position, answers (``<condition>.<questionnaire>.<item>``) and outcomes
    (``<condition>.outcome.<measure>``), then the final answers (``final.<questionnaire>.<item>``)."""
    plan = store.plan()
    cells: dict[str, dict[str, object]] = {p: {} for p in people["participant"]}
    columns: list[str] = []

    def put(pid: str, column: str, value: object) -> None:
        if column not in columns:
            columns.append(column)
        cells.setdefault(pid, {})[column] = value

    order = {c: i for i, c in enumerate(store.protocol.condition_names)}
    for cond in store.protocol.condition_names:
        columns.append(f"{cond}.position")
    for pid, cond, pos in zip(plan["participant"], plan["condition"], plan["position"]):
        if pid in cells:
            cells[pid][f"{cond}.position"] = int(pos)
    qorder = {q: i for i, q in enumerate(store.protocol.questionnaires.after_each)}
    resp = responses.assign(
        _c=responses["condition"].map(order), _q=responses["questionnaire"].map(qorder)
    )
    for r in resp.sort_values(["_c", "_q"], kind="stable").itertuples(index=False):
        put(str(r.participant), f"{r.condition}.{r.questionnaire}.{r.item}", r.value)
    outs = outcomes.assign(_c=outcomes["condition"].map(order))
    for o in outs.sort_values(["_c"], kind="stable").itertuples(index=False):
        put(str(o.participant), f"{o.condition}.outcome.{o.measure}", o.value)
    for f in final.itertuples(index=False):
        put(str(f.participant), f"final.{f.questionnaire}.{f.item}", f.value)
    extra = pd.DataFrame(
        [[cells[p].get(c) for c in columns] for p in people["participant"]], columns=columns
    )
    return pd.concat([people.reset_index(drop=True), extra], axis=1)


def events_lines(store: Store) -> list[str]:
    """One JSON object per event of a done session: participant, condition, position, seq,
    t, type, payload (sorted keys), in plan order."""
    ev = store.events()
    ev = ev.loc[ev["state"] == "done"]
    if ev.empty:
        return []
    plan = store.plan()
    rank = {(p, c): i for i, (p, c) in enumerate(zip(plan["participant"], plan["condition"]))}
    positions = dict(zip(zip(plan["participant"], plan["condition"]), plan["position"]))
    keys = [rank[(p, c)] for p, c in zip(ev["participant"], ev["condition"])]
    ev = ev.assign(_r=keys).sort_values(["_r", "seq"], kind="stable")
    lines = []
    for r in ev.to_dict("records"):
        record = {
            "participant": r["participant"],
            "condition": r["condition"],
            "position": int(positions[(r["participant"], r["condition"])]),
            "seq": int(r["seq"]),
            "t": float(r["t"]),
            "type": r["type"],
            "payload": r["payload"],
        }
        lines.append(json.dumps(record, sort_keys=True, separators=(",", ":")))
    return lines


def export_study(store: Store, out: str | Path) -> list[Path]:
    """Write every export of `store` into `out` (created if needed; files of the same names
    are replaced) and the Psych-DS dataset into ``out/psychds``; returns the paths written."""
    from study.psychds import write_psychds

    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    tabs = tables(store)
    paths = [write_csv(tabs[name], out / f"{name}.csv") for name in tabs]
    lines = events_lines(store)
    events = out / "events.jsonl"
    events.write_text("".join(line + "\n" for line in lines), encoding="utf-8")
    proto = out / "protocol.yaml"
    proto.write_text(store.protocol.text, encoding="utf-8")
    paths += [events, proto]
    if store.protocol.hypotheses_raw:
        hyp = out / "hypotheses.yaml"
        raw = [dict(h) for h in store.protocol.hypotheses_raw]
        hyp.write_text(
            yaml.safe_dump({"hypotheses": raw}, sort_keys=False, allow_unicode=True),
            encoding="utf-8",
        )
        paths.append(hyp)
    paths += write_psychds(store, tabs, out / "psychds")
    return paths
