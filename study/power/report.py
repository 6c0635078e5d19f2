"""The sweep's outputs: power.csv, the power curves, the recommended N and a short report."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from study.power.sweep import PowerResult

__all__ = ["TARGETS", "format_table", "n_text", "recommend", "write_outputs"]

#: the power levels the report recommends an N for
TARGETS = (0.8, 0.9)


def recommend(table: pd.DataFrame, targets: tuple[float, ...] = TARGETS) -> pd.DataFrame:
    """Per hypothesis and effect scale: the smallest N of the sweep whose estimated power
    reaches each target (NaN when none does: more participants than the largest N needed)."""
    rows = []
    for (hyp, scale), g in table.groupby(["hypothesis", "effect_scale"], sort=False):
        g = g.sort_values("N")
        row: dict[str, Any] = {"hypothesis": hyp, "effect_scale": scale}
        for t in targets:
            ok = g.loc[g["power"] >= t, "N"]
            row[f"N_{round(t * 100)}"] = float(ok.iloc[0]) if len(ok) else np.nan
        rows.append(row)
    return pd.DataFrame(rows)


def n_text(value: Any, largest: int) -> str:
    """A recommended N as text: the number, or "> largest" when no N of the sweep sufficed."""
    value = float(value)
    return f"> {largest}" if np.isnan(value) else str(int(value))


def format_table(table: pd.DataFrame) -> str:
    """The power table as aligned text (one row per hypothesis, N and scale)."""
    t = table.copy()
    t["power"] = t["power"].map(lambda v: f"{v:.3f}")
    t["95% CI"] = [f"[{a:.3f}, {b:.3f}]" for a, b in zip(table["ci_low"], table["ci_high"])]
    cols = ["hypothesis", "measure", "N", "effect_scale", "replicates", "power", "95% CI"]
    return t[cols].to_string(index=False)


def _figure(table: pd.DataFrame, path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    scales = list(dict.fromkeys(table["effect_scale"]))
    fig, axes = plt.subplots(
        1, len(scales), figsize=(4.2 * len(scales), 3.4), squeeze=False, sharey=True
    )
    for ax, scale in zip(axes[0], scales):
        sub = table[table["effect_scale"] == scale]
        for hyp, g in sub.groupby("hypothesis", sort=False):
            g = g.sort_values("N")
            line = ax.plot(g["N"], g["power"], marker="o", label=str(hyp))[0]
            ax.fill_between(g["N"], g["ci_low"], g["ci_high"], color=line.get_color(), alpha=0.15)
        for t in TARGETS:
            ax.axhline(t, color="0.6", lw=0.8, ls="--")
        ax.set_title(f"effect scale {scale:g}")
        ax.set_xlabel("participants N")
        ax.set_ylim(-0.02, 1.02)
    axes[0][0].set_ylabel("power (95% CI)")
    axes[0][-1].legend(fontsize=7, loc="lower right")
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def write_outputs(result: PowerResult, executor: str) -> dict[str, Path]:
    """Write power.csv, recommended_n.csv, power_curves.png and report.md into the sweep's
    directory; returns their paths."""
    out = Path(result.settings.out)
    s = result.settings
    paths = {
        "power": out / "power.csv",
        "recommended": out / "recommended_n.csv",
        "figure": out / "power_curves.png",
        "report": out / "report.md",
    }
    table = result.table
    table.to_csv(paths["power"], index=False, float_format="%.6f")
    rec = recommend(table)
    rec.to_csv(paths["recommended"], index=False)
    _figure(table, paths["figure"])
    largest = max(s.participants)
    rec_lines = [
        f"| {r['hypothesis']} | {float(r['effect_scale']):g} | {n_text(r['N_80'], largest)} | "
        f"{n_text(r['N_90'], largest)} |"
        for r in rec.to_dict("records")
    ]
    c = result.counts
    lines = [
        f"# Power of the hypotheses of {Path(s.protocol).name}",
        "",
        "SIMULATED participants: this estimates power under the simulation's response model;",
        "it is a planning aid, not evidence.",
        "",
        f"- N: {', '.join(map(str, s.participants))}; effect scales: "
        f"{', '.join(f'{v:g}' for v in s.effect_scales)}; {s.replicates} replicates each; "
        f"master seed {s.seed}; executor {executor}.",
        "- Power = share of replicates whose analysis (rm-ANOVA with the protocol's sphericity "
        "rule, post-hoc tests with its p adjustment, its alpha) confirms the hypothesis; 95% "
        "Wilson CI.",
        "- Effect scale s: in every profile, each latent construct's difference from its mean "
        "over the conditions is multiplied by s (1 = the response model as specified, 0 = no "
        "condition effect).",
        f"- Reused (fast path): {c.get('profiles', 0)} participant profiles, each run once "
        "through every condition on the real task core (segmentation, crop, path, MuJoCo "
        f"validation; {c.get('profiles_simulated', 0)} simulated in this run, the rest read "
        "from profiles/): their experiences (inputs, feedback, failures, coverage, time) and "
        "objective outcomes. Drawn afresh per replicate: which profile fills each slot of the "
        "counterbalancing (one with that slot's order), the answer tendencies, session form "
        "and item noise of every questionnaire answer.",
        f"- Chunks: {c.get('chunks', 0)} ({c.get('chunks_reused', 0)} read back from an "
        "earlier run).",
        "",
        "## Recommended N (smallest N of the sweep reaching the power)",
        "",
        "| hypothesis | effect scale | N for 80% | N for 90% |",
        "|---|---:|---:|---:|",
        *rec_lines,
        "",
        "## Power",
        "",
        "```",
        format_table(table),
        "```",
        "",
        f"Figure: {paths['figure'].name}. Table: {paths['power'].name}.",
        "",
    ]
    paths["report"].write_text("\n".join(lines))
    return paths
