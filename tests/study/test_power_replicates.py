"""The per-replicate part of the power fast path against the reference implementations:
`answer_questionnaire` (the simulated participant's answers), `analysis.score_responses` and
`analysis.analyze` (the analysis pipeline's verdicts). Profiles are synthetic (power_fakes)."""

from __future__ import annotations

import dataclasses

import numpy as np
import pandas as pd
import pytest
from power_fakes import fake_profile, tiny_protocol

from analysis import analyze, score_responses
from analysis.questionnaires import builtin_registry
from study import load_protocol
from study.power.fastpath import ProfileTable, profile_orders
from study.power.replicates import QuestionnaireModel, ReplicateSampler, replicate_seed
from study.power.sweep import ChunkTask, analyse_chunk
from study.simulated import CONSTRUCTS, SimulationParams, Traits, answer_questionnaire


@pytest.fixture(scope="module")
def setup(tmp_path_factory):
    path = tiny_protocol(tmp_path_factory.mktemp("proto"))
    protocol = load_protocol(path)
    params = SimulationParams.from_mapping(protocol.simulation)
    orders = profile_orders(protocol, 6)
    profiles = [fake_profile(pid, o, k) for k, (pid, o) in enumerate(orders.items())]
    table = ProfileTable.build(profiles, protocol.conditions, params)
    return protocol, params, profiles, table


@pytest.mark.parametrize("name", ["tlx", "understanding", "quesi", "ueq"])
def test_answers_equal_answer_questionnaire_with_the_same_draws(setup, name):
    protocol, params, profiles, _ = setup
    model = QuestionnaireModel.of(name)
    q = builtin_registry().get(name)
    cond = protocol.conditions[1]
    exp = profiles[0].experience(cond)
    for seed in range(5):
        traits = Traits.sample(params, seed)
        expected = answer_questionnaire(
            q, q.items, exp, traits, params.responses, np.random.default_rng(seed)
        )
        # the same draws in the same order: session form first, then one per item
        rng = np.random.default_rng(seed)
        form = rng.normal(0.0, params.responses.session_sd)
        noise = np.array([rng.normal(0.0, params.responses.item_sd) for _ in q.items])
        table = ProfileTable.build([profiles[0]], [cond], params)
        got = model.answers(
            table.latent[:, :1],
            np.array([[traits.construct[c] for c in CONSTRUCTS]]),
            np.array([traits.general]),
            np.array([[form]]),
            noise[None, None, :],
        )[0, 0]
        assert got.tolist() == [expected[i] for i in q.items]


def _tidy(raw: dict[str, np.ndarray], conditions) -> pd.DataFrame:
    rows = []
    for qname, values in raw.items():
        items = builtin_registry().get(qname).items
        n, k, _ = values.shape
        for p in range(n):
            for j in range(k):
                for i, item in enumerate(items):
                    rows.append((f"S{p:02d}", conditions[j], qname, item, values[p, j, i]))
    return pd.DataFrame(
        rows, columns=["participant", "condition", "questionnaire", "item", "value"]
    )


def test_scores_equal_score_responses(setup):
    protocol, params, _, table = setup
    qs = ("understanding", "tlx", "quesi", "ueq")
    orders = list(profile_orders(protocol, 6).values())
    sampler = ReplicateSampler(table, qs, params, orders, 1.0)
    raw, _ = sampler.draw_raw(11)
    scored = sampler.draw(11)
    ref = score_responses(_tidy(raw, table.conditions))
    for measure, group in ref.groupby("measure"):
        wide = group.pivot(index="participant", columns="condition", values="value")
        wide = wide[list(table.conditions)].to_numpy()
        np.testing.assert_allclose(scored[measure], wide, rtol=0, atol=1e-12)
    assert set(ref["measure"]) | set(table.outcome_names) == set(scored)


def test_chunk_verdicts_equal_the_analysis_pipeline(setup):
    protocol, params, _, table = setup
    qs = tuple(protocol.questionnaires.after_each)
    orders = tuple(tuple(o) for o in profile_orders(protocol, 6).values())
    seeds = tuple(replicate_seed(3, 6, 1.0, r) for r in range(6))
    hyps = tuple(protocol.hypotheses)
    measures = tuple(dict.fromkeys(h.measure for h in hyps))
    a = protocol.analysis
    task = ChunkTask(
        "t", table, qs, params, orders, 1.0, seeds, hyps, measures,
        a.alpha, a.hf_threshold, a.padjust,
    )  # fmt: skip
    verdicts = analyse_chunk(task)
    sampler = ReplicateSampler(table, qs, params, orders, 1.0)
    for r, seed in enumerate(seeds):
        raw, _ = sampler.draw_raw(seed)
        result = analyze(
            _tidy(raw, table.conditions),
            hypotheses=hyps,
            alpha=a.alpha,
            hf_threshold=a.hf_threshold,
            padjust=a.padjust,
            conditions=table.conditions,
        )
        assert [v.confirmed for v in result.verdicts] == verdicts[:, r].tolist()
    assert verdicts.any() and not verdicts.all()  # the comparison is not trivially equal


def test_effect_scale_scales_differences_between_conditions(setup):
    *_, table = setup
    mean = table.latent.mean(axis=1, keepdims=True)
    np.testing.assert_array_equal(table.scaled_latent(1.0), mean + (table.latent - mean))
    zero = table.scaled_latent(0.0)
    np.testing.assert_allclose(zero - zero[:, :1], 0.0, atol=1e-12)
    half = table.scaled_latent(0.5)
    np.testing.assert_allclose(half - mean, 0.5 * (table.latent - mean), atol=1e-12)


def test_replicates_do_not_depend_on_how_they_are_batched(setup):
    protocol, params, _, table = setup
    orders = list(profile_orders(protocol, 6).values())
    sampler = ReplicateSampler(table, ("tlx",), params, orders, 1.0)
    seeds = [replicate_seed(0, 6, 1.0, r) for r in range(8)]
    whole = sampler.draw_many(seeds)
    parts = [sampler.draw_many(seeds[:3]), sampler.draw_many(seeds[3:])]
    for m in whole:
        np.testing.assert_array_equal(whole[m], np.concatenate([p[m] for p in parts]))
    assert replicate_seed(0, 6, 1.0, 0) != replicate_seed(0, 6, 1.0, 1)
    assert replicate_seed(0, 6, 1.0, 0) != replicate_seed(0, 12, 1.0, 0)
    assert replicate_seed(0, 6, 1.0, 0) != replicate_seed(0, 6, 0.5, 0)


def test_each_slot_takes_a_profile_with_its_order(setup):
    protocol, params, _, table = setup
    orders = list(profile_orders(protocol, 6).values())
    sampler = ReplicateSampler(table, ("tlx",), params, orders, 1.0)
    for seed in range(20):
        _, pick = sampler.draw_raw(seed)
        assert [table.orders[p] for p in pick] == [tuple(o) for o in orders]


def test_bad_inputs_are_named(setup):
    protocol, params, profiles, table = setup
    with pytest.raises(ValueError, match="pairwise weights"):
        QuestionnaireModel.of("tlx_weights")
    with pytest.raises(ValueError, match="no profile has the order"):
        ProfileTable.build(profiles[:1], protocol.conditions, params).candidates(
            list(profile_orders(protocol, 3).values())
        )
    with pytest.raises(ValueError, match="unknown measures"):
        ReplicateSampler(table, ("tlx",), params, [profiles[0].order], 1.0, measures=["nope"])
    with pytest.raises(ValueError, match="at least one profile"):
        ProfileTable.build([], protocol.conditions, params)
    bad = dataclasses.replace(profiles[0], experiences={})
    with pytest.raises(KeyError):
        ProfileTable.build([bad], protocol.conditions, params)
