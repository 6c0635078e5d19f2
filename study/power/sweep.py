"""A power sweep: for each N and effect scale, R simulated studies analysed as the protocol says.

Stages, each resumable from the output directory ``DIR``:

1. the protocol is copied to ``DIR/protocol.yaml`` and the settings that fix the results
   (protocol hash, master seed, profiles, chunk size) to ``DIR/power.json``; a re-run with
   other such settings is refused, one with more N, scales or replicates reuses what exists;
2. the profiles (`study.power.fastpath`) missing from ``DIR/profiles/`` are simulated on the
   real task core;
3. replicates are analysed in chunks of ``chunk`` consecutive replicates of one (N, scale);
   each finished chunk's verdicts are written at once to ``DIR/replicates/*.npz``;
   chunks already there are not recomputed.

The seed of replicate r is `replicate_seed(master, N, scale, r)`, so the verdicts do not
depend on the executor, the number of workers, the chunking order or on interruptions.
"""

from __future__ import annotations

import hashlib
import json
import shutil
import sys
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from analysis import Hypothesis
from analysis.batch_hypotheses import batch_analysis, batch_verdicts, power_table
from study.power.executors import DaskExecutor, LocalExecutor, Task, make_executor
from study.power.fastpath import (
    ProfileTable,
    load_profiles,
    missing_profiles,
    profile_orders,
    simulate_profile,
)
from study.power.replicates import ReplicateSampler, replicate_seed
from study.simulated import SimulationParams

__all__ = [
    "CHUNK_DIR",
    "MANIFEST",
    "ChunkTask",
    "PowerResult",
    "PowerSettings",
    "analyse_chunk",
    "chunk_path",
    "run_power",
    "stderr_progress",
]

MANIFEST = "power.json"
CHUNK_DIR = "replicates"
PROTOCOL_COPY = "protocol.yaml"


@dataclass(frozen=True)
class PowerSettings:
    """What a sweep computes; `check` names the first bad value."""

    protocol: Path
    participants: tuple[int, ...]
    replicates: int
    out: Path
    seed: int = 0
    effect_scales: tuple[float, ...] = (1.0,)
    profiles: int | None = None
    """Size of the profile pool (default: the largest N)."""
    chunk: int = 50
    """Replicates per task (and per file in ``DIR/replicates``)."""
    all_measures: bool = False
    """Analyse every measure the protocol gives, not only those of its hypotheses."""
    confidence: float = 0.95

    def check(self) -> None:
        if not self.participants:
            raise ValueError("--participants needs at least one N, e.g. 10,20")
        for n in self.participants:
            if isinstance(n, bool) or not isinstance(n, int) or n < 2:
                raise ValueError(f"--participants: every N must be an integer >= 2; got {n!r}")
        if len(set(self.participants)) != len(self.participants):
            raise ValueError(f"--participants lists an N twice: {list(self.participants)}")
        if isinstance(self.replicates, bool) or not isinstance(self.replicates, int):
            raise ValueError(f"--replicates must be an integer >= 1; got {self.replicates!r}")
        if self.replicates < 1:
            raise ValueError(f"--replicates must be an integer >= 1; got {self.replicates}")
        if not self.effect_scales:
            raise ValueError("--effect-scale needs at least one value, e.g. 0.5,1.0")
        for s in self.effect_scales:
            if not isinstance(s, int | float) or not np.isfinite(s) or s < 0:
                raise ValueError(f"--effect-scale: every scale must be a number >= 0; got {s!r}")
        if len(set(self.effect_scales)) != len(self.effect_scales):
            raise ValueError(f"--effect-scale lists a scale twice: {list(self.effect_scales)}")
        if self.profiles is not None and (
            isinstance(self.profiles, bool)
            or not isinstance(self.profiles, int)
            or self.profiles < 1
        ):
            raise ValueError(f"--profiles must be an integer >= 1; got {self.profiles!r}")
        if isinstance(self.chunk, bool) or not isinstance(self.chunk, int) or self.chunk < 1:
            raise ValueError(f"chunk must be an integer >= 1; got {self.chunk!r}")

    @property
    def n_profiles(self) -> int:
        return self.profiles if self.profiles is not None else max(self.participants)


@dataclass(frozen=True)
class ChunkTask:
    """Everything one chunk of replicates needs (no file access: it can run anywhere)."""

    key: str
    table: ProfileTable
    questionnaires: tuple[str, ...]
    params: SimulationParams
    slot_orders: tuple[tuple[str, ...], ...]
    effect_scale: float
    seeds: tuple[int, ...]
    hypotheses: tuple[Hypothesis, ...]
    measures: tuple[str, ...]
    alpha: float
    hf_threshold: float
    padjust: str


def analyse_chunk(task: ChunkTask) -> np.ndarray:
    """(H, R) verdicts of the chunk's replicates: sample, score, analyse, decide."""
    sampler = ReplicateSampler(
        task.table,
        task.questionnaires,
        task.params,
        task.slot_orders,
        task.effect_scale,
        measures=task.measures,
    )
    data = sampler.draw_many(task.seeds)
    analysed = {
        m: batch_analysis(
            y,
            task.table.conditions,
            alpha=task.alpha,
            hf_threshold=task.hf_threshold,
            padjust=task.padjust,
        )
        for m, y in data.items()
    }
    return batch_verdicts(task.hypotheses, analysed, alpha=task.alpha)


@dataclass
class PowerResult:
    """The sweep's table and what was done to get it."""

    table: pd.DataFrame
    """hypothesis, measure, condition, claim, N, effect_scale, replicates, confirmed, power,
    ci_low, ci_high."""
    settings: PowerSettings
    timings: dict[str, float] = field(default_factory=dict)
    counts: dict[str, int] = field(default_factory=dict)


def _sha256(path: Path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()


def _scale_label(scale: float) -> str:
    return repr(float(scale))


def chunk_path(out: Path, n: int, scale: float, index: int) -> Path:
    return Path(out) / CHUNK_DIR / f"n{n}_s{_scale_label(scale)}_c{index:05d}.npz"


def _prepare(settings: PowerSettings) -> Any:
    """Copy the protocol, write or check the manifest; returns the loaded protocol."""
    from study import load_protocol

    out = Path(settings.out)
    src = Path(settings.protocol)
    protocol = load_protocol(src)  # clear errors for a bad protocol before anything is written
    if protocol.kind != "study":
        raise ValueError(
            f"{src} is a {protocol.kind} protocol; power planning needs a study protocol "
            "(kind: study) with conditions, questionnaires and hypotheses"
        )
    if not protocol.hypotheses:
        raise ValueError(f"{src} states no hypotheses: there is nothing to estimate the power of")
    out.mkdir(parents=True, exist_ok=True)
    manifest = {
        "protocol_sha256": _sha256(src),
        "seed": int(settings.seed),
        "profiles": settings.n_profiles,
        "chunk": settings.chunk,
        "hypotheses": [h.id for h in protocol.hypotheses],
        "all_measures": settings.all_measures,
    }
    path = out / MANIFEST
    if path.exists():
        try:
            old = json.loads(path.read_text())
        except json.JSONDecodeError as exc:
            raise ValueError(f"{path} is not valid JSON ({exc}); use a new --out") from None
        diff = [k for k in manifest if old.get(k) != manifest[k]]
        if diff:
            k = diff[0]
            raise ValueError(
                f"{out} holds a sweep with {k} = {old.get(k)!r}, not {manifest[k]!r}; resume it "
                f"with the same settings or use a new --out"
            )
    else:
        shutil.copyfile(src, out / PROTOCOL_COPY)
        tmp = path.with_suffix(".tmp")
        tmp.write_text(json.dumps(manifest, indent=1) + "\n")
        tmp.replace(path)
    return load_protocol(out / PROTOCOL_COPY)


def _write_chunk(path: Path, verdicts: np.ndarray, first: int, ids: Sequence[str]) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(path.name + ".tmp.npz")
    np.savez(tmp, verdicts=verdicts, first=first, hypotheses=np.array(list(ids)))
    tmp.replace(path)


def _read_chunk(path: Path, ids: Sequence[str], size: int) -> np.ndarray | None:
    """The verdicts of a written chunk holding at least ``size`` replicates, else None."""
    try:
        with np.load(path) as f:
            v = f["verdicts"]
            if list(f["hypotheses"]) != list(ids) or v.shape[0] != len(ids) or v.shape[1] < size:
                return None
            return np.asarray(v, dtype=bool)
    except (OSError, ValueError, KeyError):
        return None  # a damaged file: compute the chunk again


def _profile_task(arg: tuple[str, str, str, list[str], int]) -> str:
    protocol_path, out, pid, order, seed = arg
    return simulate_profile(protocol_path, out, pid, order, seed)


def run_power(
    settings: PowerSettings,
    *,
    executor: str | LocalExecutor | DaskExecutor = "local",
    workers: int = 1,
    scheduler: str | None = None,
    progress: Callable[[str], None] | None = None,
) -> PowerResult:
    """Run (or resume) the sweep of ``settings``; returns the power table.

    ``executor``: "local" (``workers`` processes), "dask" (the ``scheduler`` or a LocalCluster
    of ``workers``), or an executor object, which is used and left open (to share a cluster).
    """
    settings.check()
    say = progress or (lambda _msg: None)
    out = Path(settings.out)
    t0 = time.perf_counter()
    protocol = _prepare(settings)
    params = SimulationParams.from_mapping(protocol.simulation)
    hypotheses = tuple(protocol.hypotheses)
    ids = [h.id or f"{h.measure}/{h.condition}" for h in hypotheses]
    orders = profile_orders(protocol, settings.n_profiles)
    runner = make_executor(executor, workers=workers, scheduler=scheduler)
    owned = runner is not executor
    counts: dict[str, int] = {}
    timings: dict[str, float] = {}
    try:
        todo = missing_profiles(out, orders)
        counts["profiles"] = len(orders)
        counts["profiles_simulated"] = len(todo)
        if todo:
            say(f"simulating {len(todo)} of {len(orders)} profiles on the task core")
            profile_tasks: list[Task] = [
                (
                    f"profile-{pid}",
                    _profile_task,
                    (str(out / PROTOCOL_COPY), str(out), pid, orders[pid], settings.seed),
                )
                for pid in todo
            ]
            # the task core (MuJoCo, EGL) runs in spawned processes, not forked ones
            stage = runner
            if isinstance(runner, LocalExecutor) and runner.workers > 1:
                stage = LocalExecutor(runner.workers, start_method="spawn")
            for done, (key, _path) in enumerate(stage.run(profile_tasks), start=1):
                say(f"profile {key.removeprefix('profile-')} done ({done}/{len(todo)})")
        t1 = time.perf_counter()
        timings["profiles_s"] = t1 - t0
        table = ProfileTable.build(load_profiles(out, orders), protocol.conditions, params)
        questionnaires = tuple(protocol.questionnaires.after_each)
        if settings.all_measures:
            from study.power.replicates import measure_names

            measures = tuple(measure_names(questionnaires, table.outcome_names))
        else:
            measures = tuple(dict.fromkeys(h.measure for h in hypotheses))
        chunks: dict[tuple[int, float, int], np.ndarray] = {}
        tasks: list[Task] = []
        specs: dict[str, tuple[int, float, int, int]] = {}
        for n in settings.participants:
            slot_orders = tuple(tuple(o) for o in profile_orders(protocol, n).values())
            for scale in settings.effect_scales:
                for index, first in enumerate(range(0, settings.replicates, settings.chunk)):
                    size = min(settings.chunk, settings.replicates - first)
                    path = chunk_path(out, n, scale, index)
                    kept = _read_chunk(path, ids, size) if path.exists() else None
                    if kept is not None:  # the first `size` replicates of a kept chunk
                        chunks[(n, scale, index)] = kept[:, :size]
                        continue
                    key = path.stem
                    seeds = tuple(
                        replicate_seed(settings.seed, n, scale, r)
                        for r in range(first, first + size)
                    )
                    specs[key] = (n, scale, index, first)
                    task = ChunkTask(
                        key,
                        table,
                        questionnaires,
                        params,
                        slot_orders,
                        float(scale),
                        seeds,
                        hypotheses,
                        measures,
                        float(protocol.analysis.alpha),
                        float(protocol.analysis.hf_threshold),
                        str(protocol.analysis.padjust),
                    )
                    tasks.append((key, analyse_chunk, task))
        counts["chunks"] = len(chunks) + len(tasks)
        counts["chunks_reused"] = len(chunks)
        if tasks:
            say(f"analysing {len(tasks)} chunks of up to {settings.chunk} replicates")
        for done, (key, verdicts) in enumerate(runner.run(tasks), start=1):
            n, scale, index, first = specs[key]
            _write_chunk(chunk_path(out, n, scale, index), verdicts, first, ids)
            size = min(settings.chunk, settings.replicates - first)
            chunks[(n, scale, index)] = np.asarray(verdicts, dtype=bool)[:, :size]
            if done % max(1, len(tasks) // 10) == 0 or done == len(tasks):
                say(f"chunks {done}/{len(tasks)}")
        timings["replicates_s"] = time.perf_counter() - t1
    finally:
        if owned:
            runner.close()
    rows = []
    for n in settings.participants:
        for scale in settings.effect_scales:
            n_chunks = len(range(0, settings.replicates, settings.chunk))
            verdicts = np.concatenate([chunks[(n, scale, i)] for i in range(n_chunks)], axis=1)
            t = power_table(hypotheses, verdicts, confidence=settings.confidence)
            t.insert(4, "N", n)
            t.insert(5, "effect_scale", float(scale))
            rows.append(t)
    table_df = pd.concat(rows, ignore_index=True).rename(columns={"id": "hypothesis"})
    counts["replicates"] = (
        settings.replicates * len(settings.participants) * len(settings.effect_scales)
    )
    return PowerResult(table_df, settings, timings, counts)


def stderr_progress(msg: str) -> None:
    print(msg, file=sys.stderr, flush=True)
