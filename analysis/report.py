"""The written report: `write_report` puts an `AnalysisResult` on disk as CSV tables,
``figures/*.png``, ``report.md`` and a self-contained ``report.html``."""

from __future__ import annotations

from pathlib import Path

import pandas as pd

from analysis.render import render_html, render_md
from analysis.report_content import report_blocks
from analysis.result import AnalysisResult

__all__ = ["write_report"]

_TITLE = "surfstudy analysis report"


def write_report(
    result: AnalysisResult, out_dir: str | Path, *, source: str = "", dpi: int = 80
) -> dict[str, Path]:
    """Write the tables (``scores.csv``, ``descriptives.csv``, ``anova.csv``, ``posthoc.csv``,
    UEQ and hypothesis tables when present), ``figures/*.png``, ``report.md`` and the
    self-contained ``report.html`` (figures embedded as base64 PNG) to `out_dir`."""
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    (out / "figures").mkdir(exist_ok=True)
    paths: dict[str, Path] = {}
    for name, frame in _tables(result).items():
        if frame is not None:
            paths[name] = out / f"{name}.csv"
            frame.to_csv(paths[name], index=False)
    blocks, figures = report_blocks(result, source=source, dpi=dpi)
    for name, png in figures.items():
        paths[f"figure_{name}"] = out / "figures" / f"{name}.png"
        paths[f"figure_{name}"].write_bytes(png)
    paths["report_md"] = out / "report.md"
    paths["report_md"].write_text(render_md(blocks), encoding="utf-8")
    paths["report_html"] = out / "report.html"
    paths["report_html"].write_text(render_html(blocks, _TITLE), encoding="utf-8")
    return paths


def _tables(result: AnalysisResult) -> dict[str, pd.DataFrame | None]:
    """The CSV tables by file stem, in writing order; None where the analysis has none."""
    tables: dict[str, pd.DataFrame | None] = {
        "scores": result.scores,
        "descriptives": result.descriptives,
        "anova": result.anova,
        "posthoc": result.posthoc,
        "dropped": result.dropped,
        "ueq_flags": result.ueq_flags,
        "ueq_alpha": result.ueq_alpha,
        "ueq_benchmark": result.ueq_benchmark,
        "mixed": result.mixed,
        "friedman": result.friedman,
        "final": result.final,
    }
    if result.verdicts:
        tables["hypotheses"] = pd.DataFrame(
            [
                {
                    "id": v.hypothesis.id,
                    "measure": v.hypothesis.measure,
                    "condition": v.hypothesis.condition,
                    "claim": v.hypothesis.claim,
                    "vs": "all" if v.hypothesis.vs is None else ",".join(v.hypothesis.vs),
                    "significant": v.hypothesis.significant,
                    "verdict": v.label,
                    "tests": " | ".join(v.tests),
                }
                for v in result.verdicts
            ]
        )
    return tables
