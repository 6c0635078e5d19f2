"""Directional hypotheses about conditions, and their verdicts from the post-hoc tests.

Grammar (YAML: a list, or a mapping with key ``hypotheses`` holding the list)::

    - id: H1                      # optional label
      text: T-T causes the least workload   # optional
      measure: tlx_overall        # a measure of the scores or outcomes
      condition: T-T              # the condition the claim is about
      claim: lowest               # lowest | highest | lower_than | higher_than | different
      vs: all                     # "all" (the default: every other condition) or a list
      significant: true           # default true

``lowest``/``lower_than``: the condition's mean is below the mean of every condition in
``vs``; ``highest``/``higher_than``: above. ``different``: differs from each (direction free).
With ``significant: true`` (the default) the omnibus repeated-measures ANOVA (its corrected
p) and every adjusted (Bonferroni by default) paired post-hoc test against the conditions in ``vs`` must
be below alpha, in the claimed direction; with ``significant: false`` only the direction of
the means is checked (``different`` then needs unequal means). The verdict lists the tests
that decided it.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Literal

import numpy as np
import pandas as pd
import yaml

from analysis.errors import AnalysisError

Claim = Literal["lowest", "highest", "lower_than", "higher_than", "different"]
CLAIMS: tuple[str, ...] = ("lowest", "highest", "lower_than", "higher_than", "different")
_KEYS = {"id", "text", "measure", "condition", "claim", "vs", "significant"}


class HypothesisError(AnalysisError):
    """A hypothesis is malformed or names an unknown measure or condition."""


@dataclass(frozen=True)
class Hypothesis:
    """One claim about one condition on one measure (see the module docstring)."""

    measure: str
    condition: str
    claim: Claim
    vs: tuple[str, ...] | None = None
    """The conditions compared against; None = every other condition."""
    significant: bool = True
    id: str = ""
    text: str = ""

    def __post_init__(self) -> None:
        label = self.id or f"{self.measure}/{self.condition}"
        if self.claim not in CLAIMS:
            raise HypothesisError(
                f"hypothesis {label!r}: unknown claim {self.claim!r}; accepted: {', '.join(CLAIMS)}"
            )
        for name, value in (("measure", self.measure), ("condition", self.condition)):
            if not isinstance(value, str) or not value:
                raise HypothesisError(f"hypothesis {label!r}: {name} must be a non-empty string")
        if self.vs is not None:
            if not self.vs:
                raise HypothesisError(f"hypothesis {label!r}: vs must not be an empty list")
            if self.condition in self.vs:
                raise HypothesisError(
                    f"hypothesis {label!r}: vs must not contain the condition itself "
                    f"({self.condition!r})"
                )

    def describe(self) -> str:
        """The claim in words, e.g. 'T-T has the lowest tlx_overall (significantly)'."""
        others = "every other condition" if self.vs is None else ", ".join(self.vs)
        sig = ", significantly" if self.significant else ""
        words = {
            "lowest": f"has the lowest {self.measure} (below {others}{sig})",
            "highest": f"has the highest {self.measure} (above {others}{sig})",
            "lower_than": f"has a lower {self.measure} than {others}{sig}",
            "higher_than": f"has a higher {self.measure} than {others}{sig}",
            "different": f"differs in {self.measure} from {others}{sig}",
        }[self.claim]
        return f"{self.condition} {words}"


@dataclass(frozen=True)
class Verdict:
    """The outcome of one hypothesis with the tests that decided it."""

    hypothesis: Hypothesis
    confirmed: bool
    tests: tuple[str, ...]
    """One line per deciding test: the omnibus ANOVA and each pairwise comparison."""

    @property
    def label(self) -> str:
        return "confirmed" if self.confirmed else "not confirmed"


def parse_hypotheses(data: Any, *, source: str = "hypotheses") -> tuple[Hypothesis, ...]:
    """Hypotheses from parsed YAML (a list, or ``{hypotheses: [...]}``)."""
    if isinstance(data, Mapping) and set(data) == {"hypotheses"}:
        data = data["hypotheses"]
    if not isinstance(data, Sequence) or isinstance(data, str) or not data:
        raise HypothesisError(f"{source}: expected a non-empty list of hypotheses")
    out = []
    for k, entry in enumerate(data):
        where = f"{source}: hypotheses[{k}]"
        if not isinstance(entry, Mapping):
            raise HypothesisError(f"{where}: expected a mapping; got {type(entry).__name__}")
        unknown = sorted(set(entry) - _KEYS)
        if unknown:
            raise HypothesisError(f"{where}: unknown keys {unknown}; accepted: {sorted(_KEYS)}")
        missing = [key for key in ("measure", "condition", "claim") if key not in entry]
        if missing:
            raise HypothesisError(f"{where}: missing keys {missing}")
        vs_raw = entry.get("vs", "all")
        vs: tuple[str, ...] | None
        if vs_raw == "all" or vs_raw is None:
            vs = None
        elif isinstance(vs_raw, str):
            vs = (vs_raw,)
        elif isinstance(vs_raw, Sequence):
            vs = tuple(str(v) for v in vs_raw)
        else:
            raise HypothesisError(f"{where}: vs must be 'all' or a list of conditions")
        sig = entry.get("significant", True)
        if not isinstance(sig, bool):
            raise HypothesisError(f"{where}: significant must be true or false; got {sig!r}")
        try:
            out.append(
                Hypothesis(
                    measure=str(entry["measure"]),
                    condition=str(entry["condition"]),
                    claim=entry["claim"],
                    vs=vs,
                    significant=sig,
                    id=str(entry.get("id", f"H{k + 1}")),
                    text=str(entry.get("text", "")),
                )
            )
        except HypothesisError as exc:
            raise HypothesisError(f"{where}: {exc}") from None
    return tuple(out)


def load_hypotheses(path: str | Path) -> tuple[Hypothesis, ...]:
    """Read hypotheses from a YAML file (grammar in the module docstring)."""
    p = Path(path)
    if not p.is_file():
        raise HypothesisError(f"hypotheses file not found: {p}")
    try:
        data = yaml.safe_load(p.read_text(encoding="utf-8"))
    except yaml.YAMLError as exc:
        raise HypothesisError(f"{p}: cannot parse YAML: {exc}") from None
    return parse_hypotheses(data, source=str(p))


def format_p(p: float, *, alpha: float | None = None) -> str:
    """APA p: three decimals, no leading zero; ``p < .001`` below .001, ``p > .999`` when it
    would round to 1.000. With `alpha`, as many more decimals as it takes for the printed value
    to fall on the same side of alpha as p: p = .0499 at α = .05 is printed ``p = .0499``, not
    ``p = .050``, which would read as not significant."""
    if not np.isfinite(p) or not 0 <= p <= 1:
        raise AnalysisError(f"p must be a probability in [0, 1]; got {p!r}")
    if alpha is not None and not (isinstance(alpha, int | float) and 0 < float(alpha) < 1):
        raise AnalysisError(f"alpha must be a number in (0, 1); got {alpha!r}")
    if p < 0.001:
        if alpha is None or alpha >= 0.001:
            return "p < .001"
        if p < alpha:
            return "p < " + np.format_float_positional(alpha, trim="-").removeprefix("0")
    if p >= 0.9995:
        return "p > .999"
    digits = 3
    text = f"{p:.{digits}f}"
    while alpha is not None and (float(text) < alpha) != (p < alpha) and digits < 15:
        digits += 1
        text = f"{p:.{digits}f}"
    return "p = " + text.removeprefix("0")


#: The post-hoc adjustments `analysis.posthoc` knows, by their `padjust` name, as the report
#: names them.
ADJUST_NAMES = {
    "bonf": "Bonferroni",
    "bonferroni": "Bonferroni",
    "holm": "Holm",
    "none": "unadjusted",
}


def evaluate_hypothesis(
    h: Hypothesis,
    *,
    means: Mapping[str, float],
    posthoc: pd.DataFrame,
    anova_p: float | None,
    alpha: float = 0.05,
    padjust: str = "bonf",
    unavailable: str = "",
) -> Verdict:
    """Decide `h` from the condition means of its measure, its post-hoc table (columns A, B,
    p_adj; empty or without columns when there was none) and the omnibus corrected p (None
    when no ANOVA was possible; `unavailable` then says why, e.g. too few participants).
    `padjust` names the adjustment the post-hoc p values carry (``bonf``, ``holm``, ``none``),
    for the wording."""
    if padjust not in ADJUST_NAMES:
        raise HypothesisError(
            f"padjust must be one of {', '.join(map(repr, ADJUST_NAMES))}; got {padjust!r}"
        )
    known = list(means)
    for c in (h.condition, *(h.vs or ())):
        if c not in means:
            raise HypothesisError(
                f"hypothesis {h.id!r}: unknown condition {c!r} for measure {h.measure!r}; "
                f"known: {', '.join(map(str, known))}"
            )
    others = list(h.vs) if h.vs is not None else [c for c in known if c != h.condition]
    lower = h.claim in ("lowest", "lower_than")
    higher = h.claim in ("highest", "higher_than")
    tests: list[str] = []
    ok = True
    why = f" ({unavailable})" if unavailable else ""
    if not {"A", "B", "p_adj"} <= set(posthoc.columns):
        posthoc = pd.DataFrame({"A": [], "B": [], "p_adj": []})
    if h.significant:
        if anova_p is None:
            tests.append(f"omnibus ANOVA: not available{why}")
            ok = False
        else:
            tests.append(f"omnibus ANOVA: {format_p(anova_p, alpha=alpha)}")
            ok &= anova_p < alpha
    m0 = float(means[h.condition])
    for other in others:
        m1 = float(means[other])
        direction = m0 < m1 if lower else m0 > m1 if higher else m0 != m1
        line = f"{h.condition} (M = {m0:.2f}) vs {other} (M = {m1:.2f})"
        if h.significant:
            row = posthoc.loc[
                ((posthoc["A"] == h.condition) & (posthoc["B"] == other))
                | ((posthoc["A"] == other) & (posthoc["B"] == h.condition))
            ]
            if len(row) != 1:
                tests.append(f"{line}: no post-hoc test")
                ok = False
                continue
            p = float(row["p_adj"].iloc[0])
            line += f", {ADJUST_NAMES[padjust]} {format_p(p, alpha=alpha)}"
            ok &= bool(direction) and p < alpha
        else:
            ok &= bool(direction)
        tests.append(line)
    return Verdict(h, bool(ok), tuple(tests))
