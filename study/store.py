"""The study directory and its SQLite store: participants, plan, sessions, events, answers.

A study directory holds ``study.sqlite`` (WAL journal, ``PRAGMA user_version`` = the schema
version), ``protocol.yaml`` (the snapshot of the protocol it was created from) and
``protocol.sha256``. Every write is one committed transaction, so a process killed at any
moment loses nothing that a call had returned from; events are append-only (a trigger refuses
updates, and deletes while their session exists). A read-only or full disk raises `StoreError`
and rolls the transaction back, leaving the store as it was. The schema is in docs/STUDY.md.
"""

from __future__ import annotations

import json
import math
import sqlite3
from collections.abc import Iterator, Mapping
from contextlib import contextmanager
from datetime import UTC, datetime
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from study.counterbalance import PARTICIPANT_ID_PATTERN, is_participant_id
from study.protocol import Protocol, load_protocol

__all__ = [
    "DB_NAME",
    "DEMOGRAPHICS",
    "EXPERIENCE_LEVELS",
    "SCHEMA_VERSION",
    "SESSION_STATES",
    "Store",
    "StoreError",
]

DB_NAME = "study.sqlite"
PROTOCOL_NAME = "protocol.yaml"
HASH_NAME = "protocol.sha256"
SCHEMA_VERSION = 2
"""2: adds ``final_responses`` (the questionnaires asked once after all conditions); a
version-1 store is migrated when opened for writing, and read as having none when read-only."""
SESSION_STATES = ("planned", "running", "done", "aborted")
#: optional demographics of a participant
DEMOGRAPHICS = ("age", "gender", "robotics_experience", "sanding_experience")
#: accepted values of robotics_experience and sanding_experience
EXPERIENCE_LEVELS = ("none", "some", "proficient", "professional")

_SCHEMA = """
CREATE TABLE meta (key TEXT PRIMARY KEY, value TEXT NOT NULL);
CREATE TABLE participants (
    participant TEXT PRIMARY KEY,
    simulated INTEGER NOT NULL CHECK (simulated IN (0, 1)),
    age REAL, gender TEXT, robotics_experience TEXT, sanding_experience TEXT
);
CREATE TABLE plan (
    participant TEXT NOT NULL, position INTEGER NOT NULL, condition TEXT NOT NULL,
    rank INTEGER NOT NULL,
    PRIMARY KEY (participant, position), UNIQUE (participant, condition)
);
CREATE TABLE sessions (
    session_id INTEGER PRIMARY KEY AUTOINCREMENT,
    participant TEXT NOT NULL, condition TEXT NOT NULL, position INTEGER NOT NULL,
    state TEXT NOT NULL CHECK (state IN ('planned', 'running', 'done', 'aborted')),
    started TEXT, ended TEXT, reason TEXT
);
CREATE INDEX sessions_pair ON sessions (participant, condition);
CREATE TABLE events (
    event_id INTEGER PRIMARY KEY AUTOINCREMENT,
    session_id INTEGER NOT NULL, seq INTEGER NOT NULL, t REAL NOT NULL,
    type TEXT NOT NULL, payload TEXT NOT NULL,
    UNIQUE (session_id, seq)
);
CREATE TABLE responses (
    session_id INTEGER NOT NULL, questionnaire TEXT NOT NULL, item TEXT NOT NULL,
    value REAL NOT NULL, PRIMARY KEY (session_id, questionnaire, item)
);
CREATE TABLE outcomes (
    session_id INTEGER NOT NULL, measure TEXT NOT NULL, value REAL NOT NULL,
    PRIMARY KEY (session_id, measure)
);
CREATE TRIGGER events_append_only BEFORE UPDATE ON events
BEGIN SELECT RAISE(ABORT, 'events are append-only'); END;
CREATE TRIGGER events_keep BEFORE DELETE ON events
WHEN EXISTS (SELECT 1 FROM sessions WHERE session_id = OLD.session_id)
BEGIN SELECT RAISE(ABORT, 'events are append-only'); END;
"""
#: version 2: the answers to the protocol's final questionnaires, one set per participant
_FINAL_SCHEMA = """
CREATE TABLE final_responses (
    participant TEXT NOT NULL, questionnaire TEXT NOT NULL, item TEXT NOT NULL,
    value REAL NOT NULL, answered TEXT NOT NULL,
    PRIMARY KEY (participant, questionnaire, item)
);
"""
_TABLES = ("meta", "participants", "plan", "sessions", "events", "responses", "outcomes")


class StoreError(ValueError):
    """The study store cannot be created, opened or written, or a call breaks its rules."""


def _now() -> str:
    return datetime.now(UTC).isoformat(timespec="milliseconds")


def _json_default(value: Any) -> Any:
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, np.ndarray):
        return value.tolist()
    if isinstance(value, tuple | set | frozenset):
        return list(value)
    if isinstance(value, Path):
        return str(value)
    raise TypeError(f"{type(value).__name__} is not JSON serialisable")


def _finite(value: Any, what: str) -> float:
    if isinstance(value, bool | np.bool_):
        return float(value)
    try:
        number = float(value)
    except (TypeError, ValueError):
        raise StoreError(f"{what} must be a number; got {value!r}") from None
    if not math.isfinite(number):
        raise StoreError(f"{what} must be a finite number; got {value!r}")
    return number


class Store:
    """One study directory's store; build with `Store.create` or `Store.open`."""

    def __init__(self, directory: Path, conn: sqlite3.Connection, protocol: Protocol) -> None:
        self.directory = directory
        self._conn = conn
        self._protocol = protocol
        self._has_final = True  # False: a version-1 store opened read-only

    # --- creating and opening ----------------------------------------------------------------

    @classmethod
    def create(cls, directory: str | Path, protocol_path: str | Path) -> Store:
        """A new study directory from a protocol file (validated first); refuses a directory
        that exists and is not empty."""
        d = Path(directory)
        protocol = load_protocol(protocol_path)
        if protocol.kind != "study":
            raise StoreError(
                f"{protocol_path} is a {protocol.kind} protocol; a study directory needs kind: study"
            )
        if d.exists() and (not d.is_dir() or any(d.iterdir())):
            raise StoreError(
                f"{d} exists and is not an empty directory; a new study needs a new (or empty) "
                "directory (`surfstudy status DIR` shows an existing study)"
            )
        try:
            d.mkdir(parents=True, exist_ok=True)
            (d / PROTOCOL_NAME).write_text(protocol.text, encoding="utf-8")
            (d / HASH_NAME).write_text(f"{protocol.sha256}  {PROTOCOL_NAME}\n", encoding="utf-8")
            conn = cls._connect(d / DB_NAME)
            with conn:
                conn.executescript("BEGIN;" + _SCHEMA + _FINAL_SCHEMA + "COMMIT;")
                conn.executemany(
                    "INSERT INTO meta (key, value) VALUES (?, ?)",
                    [
                        ("protocol_sha256", protocol.sha256),
                        ("protocol_source", str(protocol.path)),
                        ("created", _now()),
                    ],
                )
                conn.execute(f"PRAGMA user_version = {SCHEMA_VERSION}")
        except OSError as exc:
            raise StoreError(f"cannot create the study directory {d}: {exc}") from None
        except sqlite3.Error as exc:
            raise StoreError(f"cannot create the study store in {d}: {exc}") from None
        return cls(d, conn, load_protocol(d / PROTOCOL_NAME))

    @classmethod
    def open(cls, directory: str | Path, *, read_only: bool = False) -> Store:
        """An existing study directory; checks the schema version and the protocol hash."""
        d = Path(directory)
        db = d / DB_NAME
        if not db.is_file():
            raise StoreError(
                f"{d} is not a study directory: no {DB_NAME} (create one with `surfstudy init`)"
            )
        try:
            conn = cls._connect(db, read_only=read_only)
            version = conn.execute("PRAGMA user_version").fetchone()[0]
            tables = {
                r[0] for r in conn.execute("SELECT name FROM sqlite_master WHERE type='table'")
            }
        except sqlite3.DatabaseError as exc:
            raise StoreError(f"{db} is not a readable study store: {exc}") from None
        if version == 1 and not read_only:  # version 2 only adds final_responses
            try:
                conn.executescript(
                    f"BEGIN;{_FINAL_SCHEMA}PRAGMA user_version = {SCHEMA_VERSION};COMMIT;"
                )
            except sqlite3.Error as exc:
                raise StoreError(f"cannot migrate {db} to schema version 2: {exc}") from None
            version, tables = SCHEMA_VERSION, tables | {"final_responses"}
        if version not in (1, SCHEMA_VERSION):
            raise StoreError(
                f"{db} has schema version {version}; this surfstudy reads versions 1 and "
                f"{SCHEMA_VERSION}"
            )
        required = _TABLES + (("final_responses",) if version == SCHEMA_VERSION else ())
        missing = [t for t in required if t not in tables]
        if missing:
            raise StoreError(f"{db} lacks the tables {', '.join(missing)}: not a surfstudy store")
        snapshot = d / PROTOCOL_NAME
        protocol = load_protocol(snapshot)
        row = conn.execute("SELECT value FROM meta WHERE key = 'protocol_sha256'").fetchone()
        if row is None or row[0] != protocol.sha256:
            raise StoreError(
                f"{snapshot} does not match the protocol the study was created with (sha256 "
                f"{row[0] if row else 'missing'}, file {protocol.sha256}); restore the snapshot"
            )
        store = cls(d, conn, protocol)
        store._has_final = "final_responses" in tables
        return store

    @staticmethod
    def _connect(db: Path, *, read_only: bool = False) -> sqlite3.Connection:
        if read_only:
            conn = sqlite3.connect(f"file:{db}?mode=ro", uri=True, isolation_level=None, timeout=60)
        else:
            conn = sqlite3.connect(db, isolation_level=None, timeout=60)
            conn.execute("PRAGMA journal_mode = WAL")
        # NORMAL in WAL mode: a commit survives the process being killed (the OS keeps the
        # file); only a power cut may lose the last commits, never corrupt the store.
        conn.execute("PRAGMA synchronous = NORMAL")
        return conn

    def close(self) -> None:
        self._conn.close()

    def __enter__(self) -> Store:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    @property
    def protocol(self) -> Protocol:
        return self._protocol

    @contextmanager
    def _write(self, what: str) -> Iterator[sqlite3.Connection]:
        """One committed transaction; rolled back and re-raised as `StoreError` on failure."""
        conn = self._conn
        try:
            conn.execute("BEGIN IMMEDIATE")
        except sqlite3.Error as exc:
            raise self._error(what, exc) from None
        try:
            yield conn
            conn.execute("COMMIT")
        except BaseException as exc:
            if conn.in_transaction:
                conn.execute("ROLLBACK")
            if isinstance(exc, sqlite3.Error):
                raise self._error(what, exc) from None
            raise

    def _error(self, what: str, exc: sqlite3.Error) -> StoreError:
        text = str(exc)
        if "readonly" in text or "read-only" in text:
            hint = "the study directory or its database is read-only"
        elif "full" in text:
            hint = "the disk (or the database's size limit) is full"
        elif "locked" in text or "busy" in text:
            hint = "another process holds the database locked"
        else:
            hint = text
        return StoreError(
            f"cannot {what} in {self.directory / DB_NAME}: {hint} ({text}); nothing of this "
            "write was stored, the store is unchanged"
        )

    # --- participants --------------------------------------------------------------------------

    def add_participant(
        self,
        participant: str,
        *,
        simulated: bool,
        demographics: Mapping[str, Any] | None = None,
        overwrite: bool = False,
    ) -> None:
        """Add a pseudonymous participant (id matching `PARTICIPANT_ID_PATTERN`) with optional
        demographics (`DEMOGRAPHICS`). Adding one again with the same record does nothing;
        with a different record it is refused once the participant has data, unless
        ``overwrite`` (which also deletes their sessions, events, answers and outcomes)."""
        self._check_id(participant)
        if not isinstance(simulated, bool):
            raise StoreError(f"simulated must be true or false; got {simulated!r}")
        record = self._demographics(participant, demographics or {})
        old = self._conn.execute(
            "SELECT simulated, age, gender, robotics_experience, sanding_experience FROM participants "
            "WHERE participant = ?",
            (participant,),
        ).fetchone()
        new = (int(simulated), *(record[k] for k in DEMOGRAPHICS))
        if old is not None and tuple(old) == new and not overwrite:
            return
        has_data = self._has_data(participant)
        if old is not None and has_data and not overwrite:
            raise StoreError(
                f"participant {participant!r} already has data in {self.directory}; pass "
                "overwrite=True (--overwrite) to replace the participant and delete their sessions"
            )
        with self._write(f"add participant {participant!r}") as conn:
            if overwrite and has_data:
                self._delete_data(conn, participant)
            conn.execute(
                "INSERT OR REPLACE INTO participants VALUES (?, ?, ?, ?, ?, ?)", (participant, *new)
            )

    @staticmethod
    def _check_id(participant: object) -> None:
        if not is_participant_id(participant):
            raise StoreError(
                f"participant id {participant!r} does not match {PARTICIPANT_ID_PATTERN} (a letter, "
                "then up to 31 letters, digits, '_' or '-'; pseudonymous, no path characters)"
            )

    @staticmethod
    def _demographics(participant: str, demo: Mapping[str, Any]) -> dict[str, Any]:
        if not isinstance(demo, Mapping):
            raise StoreError(f"demographics must be a mapping; got {type(demo).__name__}")
        unknown = sorted(set(demo) - set(DEMOGRAPHICS))
        if unknown:
            raise StoreError(
                f"participant {participant!r}: unknown demographics {unknown}; accepted: "
                f"{', '.join(DEMOGRAPHICS)}"
            )
        out: dict[str, Any] = dict.fromkeys(DEMOGRAPHICS)
        age = demo.get("age")
        if age is not None:
            age = _finite(age, f"participant {participant!r}: age")
            if not 0 < age < 130:
                raise StoreError(
                    f"participant {participant!r}: age must be in (0, 130) years; got {age!r}"
                )
            out["age"] = age
        gender = demo.get("gender")
        if gender is not None:
            if not isinstance(gender, str) or not 0 < len(gender) <= 32:
                raise StoreError(
                    f"participant {participant!r}: gender must be a text of 1-32 characters; got {gender!r}"
                )
            out["gender"] = gender
        for key in ("robotics_experience", "sanding_experience"):
            level = demo.get(key)
            if level is not None and level not in EXPERIENCE_LEVELS:
                raise StoreError(
                    f"participant {participant!r}: {key} must be one of "
                    f"{', '.join(EXPERIENCE_LEVELS)}; got {level!r}"
                )
            out[key] = level
        return out

    def _has_data(self, participant: str) -> bool:
        row = self._conn.execute(
            "SELECT COUNT(*) FROM sessions WHERE participant = ? AND state != 'planned'",
            (participant,),
        ).fetchone()
        return bool(row[0])

    def _delete_data(self, conn: sqlite3.Connection, participant: str) -> None:
        ids = [
            r[0]
            for r in conn.execute(
                "SELECT session_id FROM sessions WHERE participant = ? AND state != 'planned'",
                (participant,),
            )
        ]
        marks = ",".join("?" * len(ids))
        conn.execute(f"DELETE FROM sessions WHERE session_id IN ({marks})", ids)
        for table in ("events", "responses", "outcomes"):
            conn.execute(f"DELETE FROM {table} WHERE session_id IN ({marks})", ids)
        conn.execute("DELETE FROM final_responses WHERE participant = ?", (participant,))
        self._plan_sessions(conn, [participant])

    def participants(self) -> pd.DataFrame:
        """participant, simulated (bool), age, gender, robotics_experience, sanding_experience;
        in plan order, then those not in the plan by id (never in the order they were added,
        which parallel workers change)."""
        df = pd.read_sql_query(
            "SELECT participant, simulated, age, gender, robotics_experience, sanding_experience "
            "FROM participants LEFT JOIN (SELECT participant, MIN(rank) AS r FROM plan GROUP BY "
            "participant) USING (participant) ORDER BY r IS NULL, r, participant",
            self._conn,
        )
        df["simulated"] = df["simulated"].astype(bool)
        return df

    # --- plan and sessions -----------------------------------------------------------------

    def write_plan(self, orders: Mapping[str, list[str]]) -> None:
        """Store the condition order of each participant (e.g. `study.assign_orders`); every
        order must be a permutation of the protocol's conditions. Replaces the plan of
        participants without data; refuses to change one whose sessions have begun."""
        names = list(self._protocol.condition_names)
        for pid, order in orders.items():
            self._check_id(pid)
            if sorted(map(str, order)) != sorted(names):
                raise StoreError(
                    f"plan of {pid!r}: {list(order)} is not an order of the protocol's conditions "
                    f"{', '.join(names)} (each exactly once)"
                )
            if self._has_data(pid):
                current = list(self.plan().query("participant == @pid")["condition"])
                if current != list(order):
                    raise StoreError(
                        f"participant {pid!r} has sessions already; their order cannot change"
                    )
        with self._write("write the plan") as conn:
            start = conn.execute("SELECT COALESCE(MAX(rank), 0) FROM plan").fetchone()[0]
            for k, (pid, order) in enumerate(orders.items()):
                if self._has_data(pid):
                    continue
                old = conn.execute("SELECT rank FROM plan WHERE participant = ?", (pid,)).fetchone()
                rank = old[0] if old else start + k + 1
                conn.execute("DELETE FROM plan WHERE participant = ?", (pid,))
                conn.executemany(
                    "INSERT INTO plan VALUES (?, ?, ?, ?)",
                    [(pid, pos, str(c), rank) for pos, c in enumerate(order, start=1)],
                )
            self._plan_sessions(conn, list(orders))

    @staticmethod
    def _plan_sessions(conn: sqlite3.Connection, participants: list[str]) -> None:
        """One 'planned' session per plan entry that has no session yet."""
        for pid in participants:
            conn.execute("DELETE FROM sessions WHERE participant = ? AND state = 'planned'", (pid,))
            conn.execute(
                "INSERT INTO sessions (participant, condition, position, state) "
                "SELECT p.participant, p.condition, p.position, 'planned' FROM plan p "
                "WHERE p.participant = ? AND NOT EXISTS (SELECT 1 FROM sessions s WHERE "
                "s.participant = p.participant AND s.condition = p.condition) ORDER BY p.position",
                (pid,),
            )

    def plan(self) -> pd.DataFrame:
        """participant, position (1-based), condition; in plan order."""
        return pd.read_sql_query(
            "SELECT participant, position, condition FROM plan ORDER BY rank, position", self._conn
        )

    def sessions(self) -> pd.DataFrame:
        """session_id, participant, condition, position, state, started, ended, reason."""
        return pd.read_sql_query(
            "SELECT session_id, participant, condition, position, state, started, ended, reason "
            "FROM sessions ORDER BY session_id",
            self._conn,
        )

    def start_session(self, participant: str, condition: str) -> int:
        """Begin the planned session of (participant, condition); a running one of the same
        pair (interrupted) is marked aborted first and a new attempt begins."""
        self._check_id(participant)
        if (
            self._conn.execute(
                "SELECT 1 FROM participants WHERE participant = ?", (participant,)
            ).fetchone()
            is None
        ):
            raise StoreError(
                f"unknown participant {participant!r}; add them first (add_participant)"
            )
        row = self._conn.execute(
            "SELECT position FROM plan WHERE participant = ? AND condition = ?",
            (participant, condition),
        ).fetchone()
        if row is None:
            raise StoreError(
                f"({participant!r}, {condition!r}) is not in the plan; planned conditions: "
                f"{', '.join(self._protocol.condition_names)} for the participants of `plan`"
            )
        position = row[0]
        states = dict(
            self._conn.execute(
                "SELECT state, MAX(session_id) FROM sessions WHERE participant = ? AND condition = ? "
                "GROUP BY state",
                (participant, condition),
            ).fetchall()
        )
        if "done" in states:
            raise StoreError(
                f"the session of {participant!r} in {condition!r} is done already; overwrite the "
                "participant to run it again"
            )
        with self._write(f"start the session {participant}/{condition}") as conn:
            conn.execute(
                "UPDATE sessions SET state = 'aborted', ended = ?, reason = 'interrupted; restarted' "
                "WHERE participant = ? AND condition = ? AND state = 'running'",
                (_now(), participant, condition),
            )
            planned = conn.execute(
                "SELECT session_id FROM sessions WHERE participant = ? AND condition = ? AND "
                "state = 'planned'",
                (participant, condition),
            ).fetchone()
            if planned is not None:
                conn.execute(
                    "UPDATE sessions SET state = 'running', started = ? WHERE session_id = ?",
                    (_now(), planned[0]),
                )
                return int(planned[0])
            cur = conn.execute(
                "INSERT INTO sessions (participant, condition, position, state, started) "
                "VALUES (?, ?, ?, 'running', ?)",
                (participant, condition, position, _now()),
            )
            return int(cur.lastrowid or 0)

    def _running(self, session_id: int) -> None:
        row = self._conn.execute(
            "SELECT state FROM sessions WHERE session_id = ?", (int(session_id),)
        ).fetchone()
        if row is None:
            raise StoreError(f"no session {session_id!r} in {self.directory}")
        if row[0] != "running":
            raise StoreError(
                f"session {session_id} is {row[0]}, not running; it takes no more data"
            )

    def finish_session(self, session_id: int) -> None:
        """Mark a running session done (its data are final)."""
        self._running(session_id)
        with self._write(f"finish session {session_id}") as conn:
            conn.execute(
                "UPDATE sessions SET state = 'done', ended = ? WHERE session_id = ?",
                (_now(), int(session_id)),
            )

    def abort_session(self, session_id: int, reason: str) -> None:
        """Mark a running session aborted with the reason; its events stay."""
        self._running(session_id)
        if not isinstance(reason, str) or not reason.strip():
            raise StoreError("abort_session needs a reason (non-empty text)")
        with self._write(f"abort session {session_id}") as conn:
            conn.execute(
                "UPDATE sessions SET state = 'aborted', ended = ?, reason = ? WHERE session_id = ?",
                (_now(), reason, int(session_id)),
            )

    def next_unfinished(self) -> tuple[str, str] | None:
        """The first (participant, condition) of the plan without a done session."""
        row = self._conn.execute(
            "SELECT p.participant, p.condition FROM plan p WHERE NOT EXISTS (SELECT 1 FROM "
            "sessions s WHERE s.participant = p.participant AND s.condition = p.condition AND "
            "s.state = 'done') ORDER BY p.rank, p.position LIMIT 1"
        ).fetchone()
        return None if row is None else (str(row[0]), str(row[1]))

    # --- session data ----------------------------------------------------------------------------

    def log_event(self, session_id: int, type: str, payload: Mapping[str, Any], t: float) -> None:
        """Append one event (``t``: session time in seconds, simulated or wall), committed at once."""
        self._running(session_id)
        if not isinstance(type, str) or not type:
            raise StoreError(f"event type must be a non-empty text; got {type!r}")
        time_s = _finite(t, f"event {type!r}: t")
        try:
            text = json.dumps(
                dict(payload),
                sort_keys=True,
                separators=(",", ":"),
                allow_nan=False,
                default=_json_default,
            )
        except (TypeError, ValueError) as exc:
            raise StoreError(
                f"event {type!r}: payload is not JSON (finite numbers only): {exc}"
            ) from None
        with self._write(f"log event {type!r}") as conn:
            conn.execute(
                "INSERT INTO events (session_id, seq, t, type, payload) VALUES (?, (SELECT "
                "COALESCE(MAX(seq), 0) + 1 FROM events WHERE session_id = ?), ?, ?, ?)",
                (int(session_id), int(session_id), time_s, type, text),
            )

    def events(self, session_id: int | None = None) -> pd.DataFrame:
        """session_id, participant, condition, state, seq, t, type, payload (a dict)."""
        where, args = (
            ("WHERE e.session_id = ?", (int(session_id),)) if session_id is not None else ("", ())
        )
        df = pd.read_sql_query(
            "SELECT e.session_id, s.participant, s.condition, s.state, e.seq, e.t, e.type, e.payload "
            f"FROM events e JOIN sessions s USING (session_id) {where} ORDER BY e.session_id, e.seq",
            self._conn,
            params=args,
        )
        df["payload"] = [json.loads(p) for p in df["payload"]]
        return df

    def add_responses(
        self, session_id: int, questionnaire: str, answers: Mapping[str, Any]
    ) -> None:
        """Store one questionnaire's answers (item -> value) of a running session."""
        self._running(session_id)
        if not isinstance(questionnaire, str) or not questionnaire:
            raise StoreError(f"questionnaire must be a non-empty name; got {questionnaire!r}")
        if not answers:
            raise StoreError(f"questionnaire {questionnaire!r}: no answers given")
        rows = [
            (
                int(session_id),
                questionnaire,
                str(item),
                _finite(v, f"{questionnaire} item {item!r}"),
            )
            for item, v in answers.items()
        ]
        try:
            with self._write(f"store the {questionnaire} answers") as conn:
                conn.executemany("INSERT INTO responses VALUES (?, ?, ?, ?)", rows)
        except StoreError as exc:
            if "UNIQUE" in str(exc):
                raise StoreError(
                    f"session {session_id} has {questionnaire!r} answers already; each item is "
                    "answered once"
                ) from None
            raise

    def add_outcomes(self, session_id: int, outcomes: Mapping[str, Any]) -> None:
        """Store the objective outcomes (measure -> value) of a running session."""
        self._running(session_id)
        rows = [
            (int(session_id), str(m), _finite(v, f"outcome {m!r}")) for m, v in outcomes.items()
        ]
        try:
            with self._write("store the outcomes") as conn:
                conn.executemany("INSERT INTO outcomes VALUES (?, ?, ?)", rows)
        except StoreError as exc:
            if "UNIQUE" in str(exc):
                raise StoreError(
                    f"session {session_id} has one of {sorted(outcomes)} already"
                ) from None
            raise

    def add_final_responses(
        self, participant: str, questionnaire: str, answers: Mapping[str, Any]
    ) -> None:
        """Store one final questionnaire's answers (item -> value) of `participant`: one of the
        protocol's ``questionnaires.final``, asked once after every planned condition is done."""
        self._check_id(participant)
        final = self._protocol.questionnaires.final
        if questionnaire not in final:
            raise StoreError(
                f"{questionnaire!r} is not a final questionnaire of the protocol; final: "
                f"{', '.join(final) or 'none'}"
            )
        if not answers:
            raise StoreError(f"final questionnaire {questionnaire!r}: no answers given")
        todo = self._conn.execute(
            "SELECT p.condition FROM plan p WHERE p.participant = ? AND NOT EXISTS (SELECT 1 "
            "FROM sessions s WHERE s.participant = p.participant AND s.condition = p.condition "
            "AND s.state = 'done') ORDER BY p.position",
            (participant,),
        ).fetchall()
        planned = self._conn.execute(
            "SELECT 1 FROM plan WHERE participant = ?", (participant,)
        ).fetchone()
        if planned is None or todo:
            left = ", ".join(r[0] for r in todo) if todo else "no plan"
            raise StoreError(
                f"participant {participant!r} has not finished every condition ({left}); final "
                "questionnaires are asked after all of them"
            )
        when = _now()
        rows = [
            (
                participant,
                questionnaire,
                str(item),
                _finite(v, f"final {questionnaire} item {item!r}"),
                when,
            )
            for item, v in answers.items()
        ]
        try:
            with self._write(f"store the final {questionnaire} answers") as conn:
                conn.executemany("INSERT INTO final_responses VALUES (?, ?, ?, ?, ?)", rows)
        except StoreError as exc:
            if "UNIQUE" in str(exc):
                raise StoreError(
                    f"participant {participant!r} has final {questionnaire!r} answers already; "
                    "each item is answered once"
                ) from None
            raise

    def final_responses_table(self) -> pd.DataFrame:
        """participant, questionnaire, item, value of the final questionnaires, in plan order
        (the questionnaires in the protocol's order)."""
        columns = ["participant", "questionnaire", "item", "value"]
        if not self._has_final:
            return pd.DataFrame(
                {c: pd.Series(dtype=float if c == "value" else object) for c in columns}
            )
        df = pd.read_sql_query(
            "SELECT f.participant, f.questionnaire, f.item, f.value FROM final_responses f "
            "LEFT JOIN (SELECT participant, MIN(rank) AS r FROM plan GROUP BY participant) "
            "USING (participant) ORDER BY r IS NULL, r, f.participant, "
            "f.item GLOB '*[^0-9]*', CAST(f.item AS INTEGER), f.item",
            self._conn,
        )
        order = {q: i for i, q in enumerate(self._protocol.questionnaires.final)}
        df = df.assign(_q=df["questionnaire"].map(order).fillna(len(order)))
        ranks = {p: i for i, p in enumerate(dict.fromkeys(df["participant"]))}
        df = df.assign(_p=df["participant"].map(ranks))
        return (
            df.sort_values(["_p", "_q"], kind="stable")
            .drop(columns=["_p", "_q"])
            .reset_index(drop=True)[columns]
        )

    # --- tidy tables of done sessions -----------------------------------------------------------

    def responses_table(self) -> pd.DataFrame:
        """participant, condition, questionnaire, item, value, order_position of done sessions
        (the tidy responses `surfstudy analyze` reads), in plan order."""
        return pd.read_sql_query(
            "SELECT s.participant, s.condition, r.questionnaire, r.item, r.value, "
            "s.position AS order_position FROM responses r JOIN sessions s USING (session_id) "
            "JOIN plan p ON p.participant = s.participant AND p.condition = s.condition "
            "WHERE s.state = 'done' ORDER BY p.rank, s.position, r.questionnaire, "
            # items that are numbers by value ('2' before '10'), then the named ones
            "r.item GLOB '*[^0-9]*', CAST(r.item AS INTEGER), r.item",
            self._conn,
        )

    def outcomes_table(self) -> pd.DataFrame:
        """participant, condition, measure, value of done sessions, in plan order."""
        return pd.read_sql_query(
            "SELECT s.participant, s.condition, o.measure, o.value FROM outcomes o "
            "JOIN sessions s USING (session_id) JOIN plan p ON p.participant = s.participant AND "
            "p.condition = s.condition WHERE s.state = 'done' ORDER BY p.rank, s.position, o.measure",
            self._conn,
        )
