"""The power sweep: executors agree exactly, a killed run resumes to the same result, a worker
that dies does not lose the sweep, bad settings are named. The profiles are synthetic
(power_fakes: a FAKE fast path, so that these tests take seconds); the real profile stage is
tested in test_power_profiles.py."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from power_fakes import tiny_protocol, write_fake_profiles

from study import load_protocol
from study.cli import main
from study.power import PowerSettings, run_power, write_outputs
from study.power.executors import DASK_MISSING, DaskExecutor, ExecutorError, LocalExecutor
from study.power.fastpath import ProfileTable, load_profiles, profile_orders
from study.power.replicates import replicate_seed
from study.power.sweep import CHUNK_DIR, ChunkTask, analyse_chunk
from study.simulated import SimulationParams

ROOT = Path(__file__).resolve().parents[2]
N_PROFILES = 6


@pytest.fixture
def proto(tmp_path):
    return tiny_protocol(tmp_path)


@pytest.fixture(scope="module")
def cluster():
    """One Dask LocalCluster of two worker processes for the module (starting one is slow)."""
    pytest.importorskip("dask.distributed")
    ex = DaskExecutor(workers=2)
    yield ex
    ex.close()


def _sweep(proto: Path, out: Path, **kw) -> PowerSettings:
    write_fake_profiles(out, proto, N_PROFILES)
    base = {
        "protocol": proto,
        "participants": (3, 6),
        "replicates": 40,
        "out": out,
        "seed": 7,
        "effect_scales": (0.5, 1.0),
        "profiles": N_PROFILES,
        "chunk": 10,
    }
    base.update(kw)
    return PowerSettings(**base)


def _csv(settings: PowerSettings, result) -> bytes:
    return write_outputs(result, "test")["power"].read_bytes()


def test_local_pool_and_dask_cluster_give_identical_power_csv(proto, tmp_path, cluster):
    inline = _sweep(proto, tmp_path / "inline")
    pool = _sweep(proto, tmp_path / "pool")
    dask = _sweep(proto, tmp_path / "dask")
    a = _csv(inline, run_power(inline))
    b = _csv(pool, run_power(pool, executor="local", workers=2))
    c = _csv(dask, run_power(dask, executor=cluster))
    assert a == b == c
    table = pd.read_csv(tmp_path / "inline" / "power.csv")
    assert len(table) == 3 * 2 * 2 and (table["replicates"] == 40).all()
    assert table["power"].between(0, 1).all() and table["power"].nunique() > 1


def test_null_effect_gives_at_most_alpha_and_effects_give_power(proto, tmp_path):
    s = _sweep(proto, tmp_path / "s", participants=(6,), replicates=200, chunk=100,
               effect_scales=(0.0, 1.0))  # fmt: skip
    t = run_power(s).table.set_index(["hypothesis", "effect_scale"])
    # H2: T-T > R-X, significant; under no condition effect its confirmations are false
    # positives of a one-sided claim (< alpha); with the model's effect it is nearly certain
    assert t.loc[("H2", 0.0), "ci_low"] <= 0.05
    assert t.loc[("H2", 1.0), "power"] > 0.9
    # H3 is a direction-only claim: under the null about half of the replicates agree
    assert 0.3 < t.loc[("H3", 0.0), "power"] < 0.7


def test_rerun_resumes_and_extends_without_recomputing(proto, tmp_path):
    out = tmp_path / "s"
    first = run_power(_sweep(proto, out, replicates=20))
    assert first.counts["chunks_reused"] == 0
    again = run_power(_sweep(proto, out, replicates=20))
    assert again.counts["chunks_reused"] == again.counts["chunks"]
    pd.testing.assert_frame_equal(first.table, again.table)
    more = run_power(_sweep(proto, out, replicates=40))
    fresh = run_power(_sweep(proto, tmp_path / "fresh", replicates=40))
    assert more.counts["chunks_reused"] == first.counts["chunks"]
    pd.testing.assert_frame_equal(more.table, fresh.table)
    # fewer replicates: the first ones of the kept chunks
    fewer = run_power(_sweep(proto, out, replicates=15))
    assert fewer.counts["chunks_reused"] == fewer.counts["chunks"]
    pd.testing.assert_frame_equal(
        fewer.table, run_power(_sweep(proto, tmp_path / "f15", replicates=15)).table
    )


def test_resume_after_a_killed_run_gives_the_uninterrupted_result(proto, tmp_path):
    args = ["--participants", "3,6", "--replicates", "160", "--seed", "5", "--chunk", "2",
            "--profiles", str(N_PROFILES), "--quiet"]  # fmt: skip
    env = {**os.environ, "PYTHONPATH": os.pathsep.join([str(ROOT), str(ROOT / "tests")])}
    killed = tmp_path / "killed"
    write_fake_profiles(killed, proto, N_PROFILES)
    cmd = [sys.executable, "-m", "study.cli", "power", str(proto), *args]
    proc = subprocess.Popen([*cmd, "--out", str(killed)], env=env, cwd=tmp_path,
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)  # fmt: skip
    chunks = killed / CHUNK_DIR
    deadline = time.monotonic() + 120
    while time.monotonic() < deadline and proc.poll() is None:
        if chunks.exists() and len(list(chunks.glob("*.npz"))) >= 15:
            break
        time.sleep(0.01)
    assert proc.poll() is None, "the sweep ended before it could be killed"
    os.kill(proc.pid, signal.SIGKILL)
    proc.wait()
    written = len(list(chunks.glob("*.npz")))
    assert 15 <= written < 160 and not (killed / "power.csv").exists()
    subprocess.run([*cmd, "--out", str(killed)], env=env, cwd=tmp_path, check=True,
                   capture_output=True)  # fmt: skip
    whole = _sweep(proto, tmp_path / "whole", participants=(3, 6), replicates=160, seed=5,
                   chunk=2, effect_scales=(1.0,))  # fmt: skip
    uninterrupted = _csv(whole, run_power(whole))
    assert (killed / "power.csv").read_bytes() == uninterrupted


def _tasks(proto: Path, out: Path, count: int) -> list:
    write_fake_profiles(out, proto, N_PROFILES)
    protocol = load_protocol(proto)
    params = SimulationParams.from_mapping(protocol.simulation)
    orders = profile_orders(protocol, N_PROFILES)
    table = ProfileTable.build(load_profiles(out, orders), protocol.conditions, params)
    hyps = tuple(protocol.hypotheses)
    slots = tuple(tuple(o) for o in profile_orders(protocol, 6).values())
    tasks = []
    for c in range(count):
        seeds = tuple(replicate_seed(1, 6, 1.0, r) for r in range(c * 100, (c + 1) * 100))
        task = ChunkTask(
            f"c{c}", table, ("understanding", "tlx"), params, slots, 1.0, seeds, hyps,
            ("tlx_overall", "understanding_overall", "tlx_mental"), 0.05, 0.75, "bonf",
        )  # fmt: skip
        tasks.append((f"c{c}", analyse_chunk, task))
    return tasks


def test_a_local_worker_killed_mid_sweep_loses_nothing(proto, tmp_path):
    tasks = _tasks(proto, tmp_path, 16)
    expected = {key: fn(arg) for key, fn, arg in tasks}
    ex = LocalExecutor(2)
    got = {}
    for key, result in ex.run(tasks):
        if not got:  # the first result: kill a worker while the others are still queued
            os.kill(ex.worker_pids()[0], signal.SIGKILL)
        got[key] = result
    assert ex.restarts >= 1
    assert set(got) == set(expected)
    for key in expected:
        np.testing.assert_array_equal(got[key], expected[key])


def test_a_dask_worker_killed_mid_sweep_loses_nothing(proto, tmp_path, cluster):
    tasks = _tasks(proto, tmp_path, 16)
    expected = {key: fn(arg) for key, fn, arg in tasks}
    pids = list(cluster.client.run(os.getpid).values())
    assert len(pids) == 2
    got = {}
    for key, result in cluster.run(tasks):
        if not got:  # the first result: kill a worker process while tasks are pending
            os.kill(pids[0], signal.SIGKILL)
        got[key] = result
    assert set(got) == set(expected)
    for key in expected:
        np.testing.assert_array_equal(got[key], expected[key])


def test_cli_prints_the_power_table(proto, tmp_path, capsys):
    out = tmp_path / "s"
    write_fake_profiles(out, proto, N_PROFILES)
    code = main(["power", str(proto), "--participants", "3,6", "--replicates", "20",
                 "--profiles", str(N_PROFILES), "--out", str(out), "--quiet"])  # fmt: skip
    text = capsys.readouterr().out
    assert code == 0
    assert "hypothesis" in text and "95% CI" in text and "recommended N" in text
    for name in ("power.csv", "recommended_n.csv", "power_curves.png", "report.md"):
        assert (out / name).stat().st_size > 0
    assert "Reused (fast path)" in (out / "report.md").read_text()


def test_bad_settings_are_named(proto, tmp_path, monkeypatch, capsys):
    s = _sweep(proto, tmp_path / "s")
    for kw, match in [
        ({"participants": ()}, "at least one N"),
        ({"participants": (1,)}, "integer >= 2"),
        ({"participants": (3, 3)}, "twice"),
        ({"replicates": 0}, "replicates"),
        ({"effect_scales": (-1.0,)}, "effect-scale"),
        ({"profiles": 0}, "profiles"),
        ({"chunk": 0}, "chunk"),
    ]:
        with pytest.raises(ValueError, match=match):
            run_power(PowerSettings(**{**s.__dict__, **kw}))
    run_power(s)
    with pytest.raises(ValueError, match="seed = 7, not 8"):
        run_power(PowerSettings(**{**s.__dict__, "seed": 8}))
    with pytest.raises(ValueError, match="segmentation_evaluation protocol"):
        run_power(PowerSettings(**{**s.__dict__, "protocol": ROOT / "protocols/test_object.yaml",
                                   "out": tmp_path / "t"}))  # fmt: skip
    with pytest.raises(ValueError, match="unknown executor"):
        run_power(s, executor="slurm")
    with pytest.raises(ValueError, match="--scheduler is for --executor dask"):
        run_power(s, scheduler="tcp://127.0.0.1:1")
    monkeypatch.setitem(sys.modules, "dask.distributed", None)
    with pytest.raises(ExecutorError, match=r"pip install surfstudy\[dask\]"):
        run_power(s, executor="dask")
    assert main(["power", str(proto), "--out", str(tmp_path / "u"), "--executor", "dask",
                 "--participants", "3", "--quiet"]) == 2  # fmt: skip
    assert DASK_MISSING in capsys.readouterr().err
