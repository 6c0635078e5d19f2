"""Protocols, counterbalancing, the session runner, the data store, simulated participants and the command-line interface.

Names are loaded on first use: a protocol needs `interfaces` (and so open3d), which the
``surfstudy`` entry point (study.cli) and ``surfstudy analyze`` of CSV files must not pay for.
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from study.counterbalance import (
        PARTICIPANT_ID_PATTERN,
        CounterbalanceError,
        CounterbalanceWarning,
        assign_orders,
        is_participant_id,
        latin_square,
        participant_ids,
        williams,
    )
    from study.export import export_study
    from study.protocol import OUTCOME_MEASURES, STEPS, Protocol, ProtocolError, load_protocol
    from study.runner import run_session, run_study
    from study.store import DEMOGRAPHICS, EXPERIENCE_LEVELS, SCHEMA_VERSION, Store, StoreError

#: public name -> the module that holds it
_LAZY: dict[str, str] = {
    "PARTICIPANT_ID_PATTERN": "study.counterbalance",
    "CounterbalanceError": "study.counterbalance",
    "CounterbalanceWarning": "study.counterbalance",
    "assign_orders": "study.counterbalance",
    "is_participant_id": "study.counterbalance",
    "latin_square": "study.counterbalance",
    "participant_ids": "study.counterbalance",
    "williams": "study.counterbalance",
    "export_study": "study.export",
    "OUTCOME_MEASURES": "study.protocol",
    "STEPS": "study.protocol",
    "Protocol": "study.protocol",
    "ProtocolError": "study.protocol",
    "load_protocol": "study.protocol",
    "DEMOGRAPHICS": "study.store",
    "EXPERIENCE_LEVELS": "study.store",
    "SCHEMA_VERSION": "study.store",
    "Store": "study.store",
    "StoreError": "study.store",
    "run_session": "study.runner",
    "run_study": "study.runner",
}

__all__ = [
    "DEMOGRAPHICS",
    "EXPERIENCE_LEVELS",
    "OUTCOME_MEASURES",
    "PARTICIPANT_ID_PATTERN",
    "SCHEMA_VERSION",
    "STEPS",
    "CounterbalanceError",
    "CounterbalanceWarning",
    "Protocol",
    "ProtocolError",
    "Store",
    "StoreError",
    "assign_orders",
    "export_study",
    "is_participant_id",
    "latin_square",
    "load_protocol",
    "participant_ids",
    "run_session",
    "run_study",
    "williams",
]


def __getattr__(name: str) -> Any:
    if name in _LAZY:
        return getattr(importlib.import_module(_LAZY[name]), name)
    raise AttributeError(f"module 'study' has no attribute {name!r}")
