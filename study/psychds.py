"""The study's data as a Psych-DS 1.5 dataset (https://psych-ds.github.io/).

Layout: ``dataset_description.json`` (schema.org ``@context``/``@type: Dataset``, ``name``,
``description``, ``variableMeasured`` naming every column of every data file as a
``PropertyValue``), ``README.md``, and ``data/`` with keyword-named files
``study-<workpiece>_description-<table>_data.csv`` (keywords ``[a-z]+-[a-zA-Z0-9]+``, both
from the official vocabulary: study, site, subject, session, task, condition, trial,
stimulus, description; the table name loses its non-alphanumerics, so final_responses is
``description-finalresponses``). The final questionnaires' file is written when the protocol
asks any (``questionnaires.final``). Simulated participants are flagged in every table
(column ``simulated``) and in the description.
"""

from __future__ import annotations

import json
import re
from pathlib import Path

import pandas as pd

from study.store import Store

__all__ = ["DATA_FILE_PATTERN", "SCHEMA_VERSION", "VARIABLES", "data_file_name", "write_psychds"]

#: the version of the Psych-DS specification the dataset follows
SCHEMA_VERSION = "Psych-DS 1.5.0"
#: the Psych-DS keyword file name of a data file
DATA_FILE_PATTERN = r"([a-z]+-[a-zA-Z0-9]+)(_[a-z]+-[a-zA-Z0-9]+)*_data\.csv"
#: the tables of the dataset (file keyword description-<name>); final_responses only when the
#: protocol has final questionnaires
TABLES = ("participants", "responses", "outcomes", "final_responses")

#: what every column means
VARIABLES: dict[str, str] = {
    "participant": "Pseudonymous participant id (pattern ^[A-Za-z][A-Za-z0-9_-]{0,31}$).",
    "simulated": "true when the participant is simulated (surfstudy's behaviour and response "
    "model), not a person.",
    "age": "Age in years (empty when not given).",
    "gender": "Gender as given by the participant (empty when not given).",
    "robotics_experience": "Experience with robotics: none, some, proficient or professional.",
    "sanding_experience": "Experience with sanding: none, some, proficient or professional.",
    "condition": "The interface condition of the session (protocol.yaml, conditions).",
    "questionnaire": "The questionnaire (analysis definitions: tlx, tlx_weights, quesi, ueq, "
    "understanding, ...); responses: answered after the condition; finalresponses: answered "
    "once after all conditions (the protocol's questionnaires.final).",
    "item": "The questionnaire item (tlx: subscale names; tlx_weights: subscale names, the "
    "times it was chosen in the 15 pairwise comparisons; quesi/ueq: item numbers; "
    "understanding: q1-q5).",
    "value": "responses and finalresponses: the answer on the questionnaire's scale; "
    "outcomes: the measure's value.",
    "order_position": "Position (1-based) of the condition in the participant's order.",
    "measure": "Objective outcome of the session: time_on_task_s (s), contact_points (count), "
    "iou (intersection over union of the segmented and the intended region), coverage "
    "(fraction of the target covered by the validated path), off_target_area_m2 (m^2), "
    "validation_ok (1/0).",
}


def _keyword(text: str) -> str:
    value = re.sub(r"[^A-Za-z0-9]", "", text)
    return value or "study"


def data_file_name(workpiece: str, table: str) -> str:
    """``study-<workpiece>_description-<table>_data.csv`` with the non-alphanumerics dropped."""
    return f"study-{_keyword(workpiece)}_description-{_keyword(table)}_data.csv"


def _description(store: Store, people: pd.DataFrame) -> str:
    proto = store.protocol
    n, n_sim = len(people), int(people["simulated"].sum())
    text = proto.description.strip() or proto.title
    if n_sim:
        text = (
            f"SIMULATED DATA: {n_sim} of {n} participants are simulated by surfstudy's "
            "behaviour and response model; for piloting and power planning, not evidence. " + text
        )
    return text


def _tables(store: Store) -> tuple[str, ...]:
    """The tables of this study's dataset: `TABLES`, final_responses only when asked."""
    asked = bool(store.protocol.questionnaires.final)
    return tuple(t for t in TABLES if t != "final_responses" or asked)


def write_psychds(store: Store, tables: dict[str, pd.DataFrame], out: Path) -> list[Path]:
    """Write the dataset into `out` from the exported `tables`; returns the paths written."""
    from study.export import write_csv

    data = out / "data"
    data.mkdir(parents=True, exist_ok=True)
    paths: list[Path] = []
    names: list[str] = []
    for table in _tables(store):
        df = tables[table]
        paths.append(write_csv(df, data / data_file_name(store.protocol.workpiece, table)))
        names += [c for c in df.columns if c not in names]
    people = tables["participants"]
    n_sim = int(people["simulated"].sum())
    description = {
        "@context": "https://schema.org/",
        "@type": "Dataset",
        "name": store.protocol.title,
        "schemaVersion": SCHEMA_VERSION,
        "description": _description(store, people),
        "keywords": ["surface finishing", "robot programming", "user study"]
        + (["simulated data"] if n_sim else []),
        "variableMeasured": [
            {"@type": "PropertyValue", "name": c, "description": VARIABLES.get(c, c)} for c in names
        ],
    }
    desc = out / "dataset_description.json"
    desc.write_text(json.dumps(description, indent=2, ensure_ascii=False) + "\n", encoding="utf-8")
    readme = out / "README.md"
    readme.write_text(
        f"# {store.protocol.title}\n\n{_description(store, people)}\n\n"
        "Tables in data/: participants (one row each), responses (tidy questionnaire answers "
        "after each condition), outcomes (tidy objective measures)"
        + (
            ", finalresponses (tidy answers to the questionnaires asked once after all conditions)"
            if "final_responses" in _tables(store)
            else ""
        )
        + ". The protocol is ../protocol.yaml; dataset_description.json describes every "
        "column.\n",
        encoding="utf-8",
    )
    return [*paths, desc, readme]
