"""The fast path of a power sweep: each profile's objective part simulated once, then reused.

A *profile* is one simulated participant (``P01`` ... of a ``P``-person plan of the protocol,
with that plan's condition order) run through every condition on the real task core by
`study.runner.run_session` (segmentation, crop, coverage path, MuJoCo validation). What a
session produced — its `Experience` (strokes, taps, updates, failures, coverage, time) and its
objective outcomes — is written to ``DIR/profiles/<id>.json`` when the profile is complete and
read back by every replicate; a replicate then costs questionnaire sampling and statistics only
(`study.power.replicates`). The sessions themselves are kept in ``DIR/profiles/<id>/`` (a study
store) so why a session failed can be read there.
"""

from __future__ import annotations

import dataclasses
import json
import shutil
import warnings
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from interfaces import Condition
from study.simulated import CONSTRUCTS, Experience, SimulationParams, constructs

__all__ = [
    "PROFILE_DIR",
    "Profile",
    "ProfileTable",
    "load_profiles",
    "missing_profiles",
    "profile_orders",
    "simulate_profile",
]

#: sub-directory of the sweep's output holding the profiles
PROFILE_DIR = "profiles"
_EXPERIENCE_FIELDS = tuple(f.name for f in dataclasses.fields(Experience) if f.name != "condition")


@dataclass(frozen=True)
class Profile:
    """One simulated participant's sessions: what they experienced and the objective outcomes."""

    id: str
    order: tuple[str, ...]
    experiences: dict[str, dict[str, Any]]
    """condition -> the `Experience` fields (without the condition)."""
    outcomes: dict[str, dict[str, float]]
    """condition -> objective outcome measure -> value (`study.runner.OUTCOMES`)."""

    def experience(self, condition: Condition) -> Experience:
        return Experience(condition=condition, **self.experiences[condition.name])

    def to_json(self) -> str:
        return json.dumps(
            {
                "id": self.id,
                "order": list(self.order),
                "experiences": self.experiences,
                "outcomes": self.outcomes,
            },
            sort_keys=True,
        )

    @classmethod
    def from_json(cls, text: str, *, source: str = "profile") -> Profile:
        try:
            d = json.loads(text)
            return cls(
                str(d["id"]),
                tuple(str(c) for c in d["order"]),
                {str(c): dict(v) for c, v in d["experiences"].items()},
                {
                    str(c): {str(m): float(x) for m, x in v.items()}
                    for c, v in d["outcomes"].items()
                },
            )
        except (json.JSONDecodeError, KeyError, TypeError, AttributeError, ValueError) as exc:
            raise ValueError(
                f"{source} is not a profile file ({type(exc).__name__}: {exc}); delete it to "
                "simulate the profile again"
            ) from None


def profile_orders(protocol: Any, n_profiles: int) -> dict[str, list[str]]:
    """Profile id -> condition order: the protocol's counterbalancing for ``n_profiles``."""
    from study import assign_orders

    if not isinstance(n_profiles, int) or isinstance(n_profiles, bool) or n_profiles < 1:
        raise ValueError(f"the number of profiles must be an integer >= 1; got {n_profiles!r}")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # an unbalanced pool is allowed; slots match orders
        return assign_orders(
            protocol.condition_names,
            n_profiles,
            protocol.counterbalancing.design,
            seed=protocol.counterbalancing.seed,
        )


def _profile_path(out: Path, pid: str) -> Path:
    return Path(out) / PROFILE_DIR / f"{pid}.json"


def missing_profiles(out: Path, orders: dict[str, list[str]]) -> list[str]:
    """Profiles of ``orders`` without a complete file in ``out`` (to be simulated)."""
    return [pid for pid in orders if not _profile_path(out, pid).exists()]


def simulate_profile(
    protocol_path: str, out: str, pid: str, order: Sequence[str], master_seed: int
) -> str:
    """Run profile ``pid`` through every condition of ``order`` on the real task core.

    Seeds as in `surfstudy simulate` (participant traits and session seeds from the master seed
    and the names), so a profile is the same participant whichever worker runs it. Returns the
    path of the profile file, written atomically when every session is done.
    """
    from study import Store
    from study.runner import SimulatedFactory, _protocol_environment, run_session
    from study.simulated import derive_seed

    target = _profile_path(Path(out), pid)
    if target.exists():
        return str(target)
    store_dir = target.with_suffix("")
    if store_dir.exists():  # an interrupted earlier attempt: start the profile afresh
        shutil.rmtree(store_dir)
    store_dir.parent.mkdir(parents=True, exist_ok=True)
    store = Store.create(store_dir, protocol_path)
    try:
        protocol = store.protocol
        store.write_plan({pid: list(order)})
        store.add_participant(pid, simulated=True)
        conditions = {c.name: c for c in protocol.conditions}
        factory = SimulatedFactory(int(master_seed))
        env = _protocol_environment(protocol, int(master_seed))
        experiences: dict[str, dict[str, Any]] = {}
        outcomes: dict[str, dict[str, float]] = {}
        for position, name in enumerate(order):
            seed = derive_seed(int(master_seed), pid, name)
            participant = factory(pid, conditions[name], position, seed, protocol)
            result = run_session(store, pid, conditions[name], participant, seed=seed, env=env)
            exp = participant.exp  # type: ignore[attr-defined]
            experiences[name] = {f: _plain(getattr(exp, f)) for f in _EXPERIENCE_FIELDS}
            outcomes[name] = {k: float(v) for k, v in result.items()}
    finally:
        store.close()
    profile = Profile(pid, tuple(order), experiences, outcomes)
    tmp = target.with_suffix(".json.tmp")
    tmp.write_text(profile.to_json() + "\n")
    tmp.replace(target)
    return str(target)


def _plain(value: Any) -> Any:
    if isinstance(value, np.generic):
        return value.item()
    return value


def load_profiles(out: Path, orders: dict[str, list[str]]) -> list[Profile]:
    """The profiles of ``orders`` from ``out`` (each must exist and hold its order)."""
    profiles = []
    for pid, order in orders.items():
        path = _profile_path(out, pid)
        if not path.exists():
            raise FileNotFoundError(f"profile {pid} has not been simulated: {path} is missing")
        p = Profile.from_json(path.read_text(), source=str(path))
        if p.id != pid or list(p.order) != list(order):
            raise ValueError(
                f"{path} holds profile {p.id} with order {list(p.order)}, not {pid} with "
                f"{list(order)}: the protocol's counterbalancing changed; use a new --out"
            )
        profiles.append(p)
    return profiles


@dataclass(frozen=True)
class ProfileTable:
    """The reused part of every replicate as arrays over profiles x conditions.

    ``latent[p, j, c]``: construct c of `CONSTRUCTS` of profile p in condition j (logit units,
    `study.simulated.constructs`); ``outcomes[p, j, m]``: objective measure m; ``orders``: the
    condition order of each profile (as a tuple, for matching replicate slots).
    """

    conditions: tuple[str, ...]
    constructs: tuple[str, ...]
    latent: np.ndarray
    outcome_names: tuple[str, ...]
    outcomes: np.ndarray
    orders: tuple[tuple[str, ...], ...]

    @classmethod
    def build(
        cls, profiles: Sequence[Profile], conditions: Sequence[Condition], params: SimulationParams
    ) -> ProfileTable:
        if not profiles:
            raise ValueError("a power sweep needs at least one profile")
        names = tuple(c.name for c in conditions)
        outcome_names = tuple(profiles[0].outcomes[names[0]])
        latent = np.empty((len(profiles), len(names), len(CONSTRUCTS)))
        outs = np.empty((len(profiles), len(names), len(outcome_names)))
        for p, prof in enumerate(profiles):
            for j, cond in enumerate(conditions):
                values = constructs(prof.experience(cond), params.responses)
                latent[p, j] = [values[c] for c in CONSTRUCTS]
                outs[p, j] = [prof.outcomes[cond.name][m] for m in outcome_names]
        return cls(
            names,
            tuple(CONSTRUCTS),
            latent,
            outcome_names,
            outs,
            tuple(tuple(p.order) for p in profiles),
        )

    def scaled_latent(self, effect_scale: float) -> np.ndarray:
        """The latent values with every difference between conditions times ``effect_scale``.

        For each profile and construct: mean over conditions + scale x (value - that mean).
        Scale 1 is the response model as specified, 0 removes every condition effect (the null
        hypothesis holds: the power of a significance claim is then its type-I error rate).
        """
        mean = self.latent.mean(axis=1, keepdims=True)
        return mean + float(effect_scale) * (self.latent - mean)

    def candidates(self, slot_orders: Sequence[Sequence[str]]) -> list[np.ndarray]:
        """For each replicate slot: the profiles whose order is the slot's (indices)."""
        out = []
        for i, order in enumerate(slot_orders):
            idx = np.flatnonzero([o == tuple(order) for o in self.orders])
            if idx.size == 0:
                raise ValueError(
                    f"no profile has the order {list(order)} of participant {i + 1}; simulate "
                    f"more profiles (--profiles at least the design's number of sequences, or "
                    f"the largest N)"
                )
            out.append(idx)
        return out
