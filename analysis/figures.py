"""The report's figures: bar charts with 95 % CIs and significance brackets (as the paper's
figures), and the UEQ benchmark chart. Built on `matplotlib.figure.Figure` directly, so no
pyplot state and no display are involved (the Agg canvas renders the PNG)."""

from __future__ import annotations

import io
from collections.abc import Sequence
from typing import Any

import matplotlib as mpl
import numpy as np
import pandas as pd
from matplotlib.artist import Artist
from matplotlib.axes import Axes
from matplotlib.figure import Figure
from matplotlib.ticker import MaxNLocator

from analysis.errors import AnalysisError
from analysis.ueq import CATEGORIES, BenchmarkTable

BAR_COLOR = "#7393b3"
#: Font sizes set once per figure: per-tick `tick_params` calls cost more than the drawing.
STYLE: dict[Any, Any] = {"xtick.labelsize": 8, "ytick.labelsize": 7, "axes.titlesize": 9}
BAND_COLORS = ("#2e7d32", "#8bc34a", "#fdd835", "#fb8c00", "#e53935")  # Excellent … Bad


def stars(p: float) -> str:
    """The paper's significance marks: ``**`` p < .001, ``*`` p < .05, else ``""``."""
    return "**" if p < 0.001 else "*" if p < 0.05 else ""


def draw_bars(
    ax: Axes,
    desc: pd.DataFrame,
    pairs: pd.DataFrame,
    conditions: Sequence[str],
    *,
    title: str,
    alpha: float = 0.05,
) -> None:
    """One panel: condition means with CI error bars (``desc``: condition, mean, ci_low,
    ci_high) and a bracket over every post-hoc pair (``pairs``: A, B, p_adj) with p < alpha."""
    d = desc.set_index("condition").reindex(list(conditions))
    mean = d["mean"].to_numpy(dtype=float)
    # an undefined CI (one value) or a missing condition draws no error bar, not a NaN limit
    lo = np.nan_to_num(mean - d["ci_low"].to_numpy(dtype=float))
    hi = np.nan_to_num(d["ci_high"].to_numpy(dtype=float) - mean)
    x = np.arange(len(conditions))
    ax.bar(
        x,
        mean,
        yerr=np.vstack([lo, hi]),
        color=BAR_COLOR,
        capsize=3,
        edgecolor="#33475b",
        linewidth=0.6,
    )
    ax.set_xticks(x, list(conditions))
    # an explicit y switches off matplotlib's costly automatic title placement
    ax.set_title(title, fontsize=9, y=1.0, pad=4)
    ax.yaxis.set_major_locator(MaxNLocator(nbins=4))
    shown = np.isfinite(mean)
    top = float(np.max((mean + hi)[shown])) if shown.any() else 1.0
    bottom = min(0.0, float(np.min((mean - lo)[shown]))) if shown.any() else 0.0
    span = max(top - bottom, 1e-9)
    sig = pairs.loc[pairs["p_adj"] < alpha] if len(pairs) else pairs
    pos = {c: i for i, c in enumerate(conditions)}
    level = 0
    rows = sorted(
        (
            (pos[str(a)], pos[str(b)], float(p))
            for a, b, p in zip(sig["A"], sig["B"], sig["p_adj"].to_numpy(dtype=float))
            if str(a) in pos and str(b) in pos
        ),
        key=lambda t: (abs(t[1] - t[0]), min(t)),
    )
    for a, b, p in rows:
        level += 1
        y = top + span * (0.04 + 0.11 * level)
        h = span * 0.02
        ax.plot([a, a, b, b], [y - h, y, y, y - h], color="black", linewidth=0.7)
        ax.text((a + b) / 2, y, stars(p), ha="center", va="bottom", fontsize=8)
    ax.set_ylim(bottom, top + span * (0.19 + 0.11 * level))
    ax.spines[["top", "right"]].set_visible(False)


def measure_figure(
    panels: Sequence[tuple[str, pd.DataFrame, pd.DataFrame]],
    conditions: Sequence[str],
    *,
    suptitle: str = "",
    alpha: float = 0.05,
    ncols: int = 4,
) -> Figure:
    """A grid of bar-chart panels, one per (title, descriptives, post-hoc pairs)."""
    if not panels:
        raise AnalysisError("measure_figure needs at least one panel")
    ncols = min(ncols, len(panels))
    nrows = int(np.ceil(len(panels) / ncols))
    # fixed margins: constrained layout costs more than drawing the figure itself
    fig = Figure(figsize=(3.0 * ncols, 2.5 * nrows + 0.4))
    with mpl.rc_context(STYLE):
        axes = fig.subplots(nrows, ncols, squeeze=False)
    fig.subplots_adjust(
        left=0.06,
        right=0.99,
        bottom=0.22 / nrows,
        top=1 - 0.5 / (2.5 * nrows + 0.4),
        wspace=0.25,
        hspace=0.45,
    )
    for ax, (title, desc, pairs) in zip(axes.flat, panels):
        draw_bars(ax, desc, pairs, conditions, title=title, alpha=alpha)
    for ax in list(axes.flat)[len(panels) :]:
        ax.set_visible(False)
    if suptitle:
        fig.suptitle(
            f"{suptitle} — error bars 95 % CI; * p < .05, ** p < .001 (Bonferroni)", fontsize=10
        )
    return fig


def ueq_benchmark_figure(
    means: pd.DataFrame, table: BenchmarkTable, conditions: Sequence[str]
) -> Figure:
    """The benchmark bands per UEQ scale (Bad … Excellent) with each condition's scale mean
    on top (``means``: condition, scale, mean); the title names the benchmark version."""
    scales = table.scales
    fig = Figure(figsize=(9.0, 4.0))
    with mpl.rc_context(STYLE):
        ax = fig.subplots()
    fig.subplots_adjust(left=0.07, right=0.78, bottom=0.1, top=0.92)
    x = np.arange(len(scales))
    lower = -1.0
    edges = np.array([table.borders[s] for s in scales])  # (6, 4), best border first
    stack = [
        np.full(len(scales), lower),
        *[edges[:, k] for k in range(3, -1, -1)],
        np.full(len(scales), 2.5),
    ]
    band_handles: list[Artist] = []
    cond_handles: list[Artist] = []
    for k in range(5):  # Bad, Below, Above, Good, Excellent
        name = CATEGORIES[4 - k]
        band = ax.bar(
            x,
            stack[k + 1] - stack[k],
            bottom=stack[k],
            width=0.8,
            color=BAND_COLORS[4 - k],
            alpha=0.55,
            label=name,
        )
        band_handles.insert(0, band.patches[0])  # legend best first
    m = means.set_index(["condition", "scale"])["mean"]
    offsets = np.linspace(-0.3, 0.3, max(len(conditions), 1))
    markers = "osD^vP*X"
    for j, cond in enumerate(conditions):
        vals = [float(m.get((cond, s), np.nan)) for s in scales]
        (line,) = ax.plot(
            x + offsets[j],
            vals,
            linestyle="none",
            marker=markers[j % len(markers)],
            markersize=7,
            markeredgecolor="black",
            color="white" if j % 2 else "#222222",
            label=str(cond),
        )
        cond_handles.append(line)
    ax.set_xticks(x, [s.capitalize() for s in scales])
    ax.set_ylim(-1.0, 2.5)
    ax.set_ylabel("scale mean (−3 … +3)", fontsize=8)
    ax.set_title(f"UEQ benchmark: {table.title} [{table.version}]", fontsize=9)
    bands = fig.legend(
        band_handles,
        list(CATEGORIES),
        title="benchmark",
        fontsize=7,
        title_fontsize=7,
        loc="upper left",
        bbox_to_anchor=(0.8, 0.92),
    )
    fig.legend(
        cond_handles,
        [str(c) for c in conditions],
        title="condition",
        fontsize=7,
        title_fontsize=7,
        loc="upper left",
        bbox_to_anchor=(0.8, 0.50),
    )
    fig.add_artist(bands)
    return fig


def to_png(fig: Figure, *, dpi: int = 80) -> bytes:
    """The figure as PNG bytes."""
    buf = io.BytesIO()
    with mpl.rc_context(STYLE):  # ticks made while drawing read the same sizes
        fig.savefig(buf, format="png", dpi=dpi, pil_kwargs={"compress_level": 3})
    return buf.getvalue()
