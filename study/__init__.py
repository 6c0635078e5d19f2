"""Protocols, counterbalancing, the session runner, the data store, simulated participants and the command-line interface."""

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
from study.protocol import OUTCOME_MEASURES, STEPS, Protocol, ProtocolError, load_protocol
from study.store import DEMOGRAPHICS, EXPERIENCE_LEVELS, SCHEMA_VERSION, Store, StoreError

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
    "is_participant_id",
    "latin_square",
    "load_protocol",
    "participant_ids",
    "williams",
]
