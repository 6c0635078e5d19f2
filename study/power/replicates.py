"""One replicate of a simulated study from the profiles: questionnaire sampling and scoring.

A replicate of N participants takes, for participant slot i, the condition order of participant
i of the protocol's N-person plan (`study.assign_orders`) and a profile with that same order drawn
at random from the pool (`fastpath.ProfileTable`), so order effects of the simulation (practice
shortens the later sessions) stay where the counterbalancing puts them. What the person answers
is drawn afresh: their general tendency and per-construct tendencies (`Traits.general`,
`Traits.construct`), the form of each session and the noise of each item, with the equations of
`study.simulated.answer_questionnaire`, vectorised over participants x conditions x items. The
answers are scored as `analysis.score_responses` scores them (`analysis.scoring.recode`, the
overall and subscale means). Objective measures (time on task, IoU, coverage, ...) come from the
drawn profiles unchanged.

Every draw of replicate r comes from its own generator seeded by `replicate_seed` (the master
seed, N, effect scale and r by name), never from the worker or the chunk that computes it.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from analysis.questionnaires import Questionnaire, builtin_registry
from analysis.scoring import recode
from study.power.fastpath import ProfileTable
from study.simulated import CONSTRUCTS, SimulationParams, derive_seed
from study.simulated.responses import WORKLOAD, _item_construct
from workpieces import as_rng

__all__ = ["QuestionnaireModel", "ReplicateSampler", "measure_names", "replicate_seed"]


def replicate_seed(master: int, n: int, effect_scale: float, replicate: int) -> int:
    """The seed of one replicate, from the master seed and the replicate's names."""
    return derive_seed(int(master), "power", str(int(n)), repr(float(effect_scale)), str(replicate))


@dataclass(frozen=True)
class QuestionnaireModel:
    """The response model of one questionnaire as arrays, and its scoring.

    ``mix[i, c]``: item i's weight on construct c (1/len of its constructs); ``sign[i]``: the
    mean of g (−1 for workload constructs, +1 otherwise) over its constructs.
    """

    q: Questionnaire
    mix: np.ndarray
    sign: np.ndarray
    reversed: np.ndarray

    @classmethod
    def of(cls, name: str) -> QuestionnaireModel:
        q = builtin_registry().get(name)
        if q.kind == "weights":
            raise ValueError(
                f"questionnaire {name!r} holds pairwise weights; the power fast path samples "
                "rating questionnaires only (use the raw TLX, or `surfstudy simulate` studies)"
            )
        index = {c: k for k, c in enumerate(CONSTRUCTS)}
        mix = np.zeros((len(q.items), len(CONSTRUCTS)))
        sign = np.zeros(len(q.items))
        for i, item in enumerate(q.items):
            names = _item_construct(q, item)
            for c in names:
                mix[i, index[c]] += 1.0 / len(names)
                sign[i] += (-1.0 if c in WORKLOAD else 1.0) / len(names)
        rev = np.array([i in q.reversed_items for i in q.items])
        return cls(q, mix, sign, rev)

    def measures(self) -> list[str]:
        """The measures `analysis.score_responses` gives for this questionnaire (no weights)."""
        out = [f"{self.q.prefix}_overall"] if self.q.overall else []
        return out + [f"{self.q.prefix}_{s.name}" for s in self.q.subscales]

    def answers(
        self,
        latent: np.ndarray,
        traits: np.ndarray,
        general: np.ndarray,
        form: np.ndarray,
        noise: np.ndarray,
    ) -> np.ndarray:
        """Raw answers (n, k, items) as `answer_questionnaire` computes them.

        ``latent`` (n, k, C) construct values, ``traits`` (n, C) per-construct tendencies,
        ``general`` (n,), ``form`` (n, k) session form, ``noise`` (n, k, items) item noise.
        """
        q = self.q
        z = (
            latent @ self.mix.T
            + (traits @ self.mix.T)[:, None, :]
            + self.sign * (general[:, None] + form)[..., None]
            + noise
        )
        p = 1.0 / (1.0 + np.exp(-z))
        raw = q.min_value + p * (q.max_value - q.min_value)
        raw = q.min_value + np.round((raw - q.min_value) / q.step) * q.step
        raw = np.where(self.reversed, q.min_value + q.max_value - raw, raw)
        return np.clip(raw, q.min_value, q.max_value)

    def score(self, raw: np.ndarray) -> dict[str, np.ndarray]:
        """Measure -> (n, k) scores of raw answers (n, k, items), as `score_responses` does."""
        q = self.q
        x = recode(q, raw)
        out: dict[str, np.ndarray] = {}
        if q.overall:
            out[f"{q.prefix}_overall"] = x.mean(axis=-1)
        for s in q.subscales:
            idx = [q.items.index(i) for i in s.items]
            out[f"{q.prefix}_{s.name}"] = x[..., idx].mean(axis=-1)
        return out


def measure_names(questionnaires: Sequence[str], outcome_names: Sequence[str]) -> list[str]:
    """Every measure a replicate can give: the questionnaires' scores, then the outcomes."""
    out: list[str] = []
    for name in questionnaires:
        out += QuestionnaireModel.of(name).measures()
    return out + list(outcome_names)


class ReplicateSampler:
    """Draws replicates of N participants at one effect scale from a `ProfileTable`."""

    def __init__(
        self,
        table: ProfileTable,
        questionnaires: Sequence[str],
        params: SimulationParams,
        slot_orders: Sequence[Sequence[str]],
        effect_scale: float,
        measures: Sequence[str] | None = None,
    ) -> None:
        self.table = table
        self.models = [QuestionnaireModel.of(q) for q in questionnaires]
        self.r = params.responses
        self.n = len(slot_orders)
        self.effect_scale = float(effect_scale)
        self.latent = table.scaled_latent(effect_scale)
        self.candidates = table.candidates(slot_orders)
        known = measure_names(questionnaires, table.outcome_names)
        wanted = known if measures is None else list(measures)
        unknown = [m for m in wanted if m not in known]
        if unknown:
            raise ValueError(f"unknown measures {unknown}; this protocol gives: {', '.join(known)}")
        self.measures = wanted

    def draw_raw(self, seed: int) -> tuple[dict[str, np.ndarray], np.ndarray]:
        """One replicate's raw answers, questionnaire -> (N, k, items) in item order, and the
        (N,) profile drawn for each slot."""
        rng = as_rng(seed)
        n, k = self.n, len(self.table.conditions)
        pick = np.array([c[rng.integers(c.size)] for c in self.candidates])
        general = rng.normal(0.0, self.r.participant_sd, n)
        traits = rng.normal(0.0, self.r.trait_sd, (n, len(CONSTRUCTS)))
        latent = self.latent[pick]
        raw: dict[str, np.ndarray] = {}
        for model in self.models:
            form = rng.normal(0.0, self.r.session_sd, (n, k))
            noise = rng.normal(0.0, self.r.item_sd, (n, k, len(model.q.items)))
            raw[model.q.name] = model.answers(latent, traits, general, form, noise)
        return raw, pick

    def draw(self, seed: int) -> dict[str, np.ndarray]:
        """Measure -> (N, k) values of one replicate (columns in the protocol's condition order)."""
        raw, pick = self.draw_raw(seed)
        out: dict[str, np.ndarray] = {}
        for model in self.models:
            out.update(model.score(raw[model.q.name]))
        for m, name in enumerate(self.table.outcome_names):
            out[name] = self.table.outcomes[pick, :, m]
        return {m: out[m] for m in self.measures}

    def draw_many(self, seeds: Sequence[int]) -> dict[str, np.ndarray]:
        """Measure -> (R, N, k) values of the replicates of ``seeds``."""
        draws = [self.draw(s) for s in seeds]
        return {m: np.stack([d[m] for d in draws]) for m in self.measures}
