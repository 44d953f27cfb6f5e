"""The HTML report: one self-contained file (jinja2 template, pandas tables, matplotlib
figures embedded as SVG data URIs) built from ``results.parquet`` and ``run.json``."""

from __future__ import annotations

import base64
import io
import json
import os
import platform
import shlex
from dataclasses import dataclass
from importlib import metadata
from pathlib import Path

import jinja2
import numpy as np
import pandas as pd
from markupsafe import Markup

from ..benchmark.runner import REFERENCE_METHOD, REFERENCE_OPTIONS
from ..problem_sets.paper_4r import PAPER_4R_ANSWERS
from ..tolerances import AGREE_TOL, REPEAT_BUDGET
from . import summary
from .shgeom import TIME_SHIFT

#: Distributions whose versions the report header lists.
VERSIONED = ("sns_vs_qp", "numpy", "scipy", "qpsolvers", "proxsuite", "osqp", "clarabel", "daqp",
             "quadprog", "piqp", "pin", "numba", "pandas", "matplotlib")

#: The SNS variants whose scale gaps get a histogram.
SNS_VARIANTS = ("sns", "sns-fast", "sns-optimal", "tp-scaled")


@dataclass
class Section:
    """An extra section of the report (closed-loop table, speed ratios ...)."""

    title: str
    html: str


def versions() -> dict[str, str]:
    """Installed versions of the package and of every solver it compares."""
    found = {}
    for name in VERSIONED:
        try:
            found[name] = metadata.version(name)
        except metadata.PackageNotFoundError:
            found[name] = "not installed"
    return found


def cpu_name() -> str:
    """The CPU model from /proc/cpuinfo (or the platform's word for it)."""
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                return f"{line.split(':', 1)[1].strip()} ({os.cpu_count()} cores)"
    except OSError:
        pass
    return f"{platform.processor() or platform.machine()} ({os.cpu_count()} cores)"


def html_table(frame: pd.DataFrame, **kw) -> str:
    """``frame`` as an HTML table without index (the report's table style)."""
    return frame.to_html(index=False, border=0, na_rep="-", **kw)


def svg_data_uri(fig) -> str:
    """A matplotlib figure as an SVG data URI for an ``<img>``; the figure is closed."""
    import matplotlib.pyplot as plt

    buffer = io.BytesIO()
    fig.savefig(buffer, format="svg", bbox_inches="tight", dpi=150)  # dpi: of the rasterized scatter points
    plt.close(fig)
    return "data:image/svg+xml;base64," + base64.b64encode(buffer.getvalue()).decode()


def figures(results: pd.DataFrame) -> list[dict]:
    """The report's figures, as ``{"title", "src"}`` with an SVG data URI."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    problems = summary.per_problem(results)
    ok = problems[~problems["status"].isin(summary.FAILED)]
    methods = list(dict.fromkeys(problems["method"]))
    out = []

    fig, ax = plt.subplots(figsize=(7, 0.35 * len(methods) + 1.2))
    data = [ok.loc[ok["method"] == m, "solve_time"].dropna().to_numpy() * 1e6 for m in methods]
    ax.boxplot([d if d.size else [np.nan] for d in data], orientation="horizontal", whis=(1, 99), showfliers=False)
    ax.set_yticks(range(1, len(methods) + 1), methods)
    ax.set_xscale("log")
    ax.set_xlabel("solve time [us] (box: quartiles, whiskers: p1-p99)")
    out.append({"title": "Solve-time distribution per method", "src": svg_data_uri(fig)})

    variants = [m for m in methods if m in SNS_VARIANTS]
    if variants:
        fig, axes = plt.subplots(1, len(variants), figsize=(3.2 * len(variants), 2.8), squeeze=False)
        for ax, m in zip(axes[0], variants):
            gaps = results.loc[results["method"] == m, "scale_gap"].to_numpy()
            ax.hist(gaps, bins=40, range=(-1, 1), log=True)
            ax.set_title(m)
            ax.set_xlabel("scale - reference scale")
        out.append({"title": "Scale gap of each SNS variant (all levels)", "src": svg_data_uri(fig)})

        levels = sorted(results["level"].unique())
        fig, axes = plt.subplots(1, len(levels), figsize=(3.2 * len(levels), 3.0), squeeze=False)
        for ax, k in zip(axes[0], levels):
            for m in variants:
                rows = results[(results["method"] == m) & (results["level"] == k)]
                ax.scatter(rows["reference_scale"], rows["scale"], s=6, alpha=0.5, label=m, rasterized=True)
            ax.plot([0, 1], [0, 1], color="k", lw=0.8)
            ax.set_title(f"level {k + 1}")
            ax.set_xlabel("reference scale")
            ax.set_ylabel("method scale")
        axes[0][0].legend(fontsize=7)
        out.append({"title": "SNS scale against the reference scale, per level", "src": svg_data_uri(fig)})

    rates = results.groupby(["method", "level"], sort=False)["priority_kept"].mean().unstack("level")
    fig, ax = plt.subplots(figsize=(7, 0.35 * len(methods) + 1.2))
    rates.loc[methods].plot.barh(ax=ax, width=0.8)
    ax.set_xlim(0, 1.0)
    ax.set_xlabel("share of problems where the lower levels did not worsen the level")
    ax.legend([f"level {k + 1}" for k in rates.columns], fontsize=7, loc="lower left")
    out.append({"title": "Priority preservation per method", "src": svg_data_uri(fig)})
    return out


def paper_table(results: pd.DataFrame) -> str:
    """The paper-4r commands and scales beside the paper's numbers (Sect. III)."""
    rows = results[(results["set"] == "paper-4r") & (results["level"] == 0)]
    if rows.empty:
        return ""
    scales = results[results["set"] == "paper-4r"].groupby("method", sort=False)["scale"].apply(list)
    table = []
    for _, row in rows.iterrows():
        paper = PAPER_4R_ANSWERS.get(row["method"])
        table.append(
            {
                "method": row["method"],
                "qdd (ours)": np.round(np.asarray(row["qdd"], dtype=float), 6).tolist(),
                "qdd (paper)": paper[0].tolist() if paper else "-",
                "scales (ours)": np.round(scales[row["method"]], 6).tolist(),
                "scales (paper)": paper[1].tolist() if paper else "-",
            }
        )
    return html_table(pd.DataFrame(table))


def _rate_formats(frame: pd.DataFrame) -> dict:
    fmt = {}
    for column in frame.columns:
        if column.endswith("_rate"):
            fmt[column] = "{:.3f}".format
        elif column.endswith("_us") or column.endswith("ratio"):
            fmt[column] = "{:.1f}".format
        elif column in ("max_box_violation", "mean_abs_gap", "max_abs_gap", "lex_gap"):
            fmt[column] = "{:.2e}".format
    return fmt


def worst_cases(results: pd.DataFrame, folder: Path) -> str:
    """The disagreements, each with the command that opens it."""
    worst = summary.disagreements(results)
    if worst.empty:
        return ""
    commands = []
    for _, row in worst.iterrows():
        set_file = folder / "sets" / f"{row['set']}.jsonl"
        method = row["method"].split("[")[0]
        commands.append(
            f"python -m sns_vs_qp solve {shlex.quote(str(set_file))} --index {row['problem_id']} "
            f"--method {method} --method {REFERENCE_METHOD}"
        )
    worst = worst.assign(command=[f"<code>{c}</code>" for c in commands])
    return html_table(worst, escape=False, formatters=_rate_formats(worst))


def optimal_shortfalls(results: pd.DataFrame) -> list[Section]:
    """Where ``sns-optimal`` still falls short of the reference, and why (none when it did not run)."""
    problems = results.loc[results["method"] == "sns-optimal", ["set", "problem_id"]].drop_duplicates()
    if problems.empty:
        return []
    short = summary.shortfalls(results, "sns-optimal")
    text = (
        f"<p>{len(short)} of {len(problems)} problems end below the reference. <em>Not executed</em>: on "
        "every pass the loop made, Algorithm 2 found no feasible scale (the lines through the commands of "
        "the saturated sets it visited miss the box), so the level has no vertex to start the optimality "
        "check from and scale 0; the reference finds a feasible scale on a saturated set the loop never "
        "reaches. <em>Below</em>: the level stopped before its largest scale, by the loop's other exits: "
        "its pass cap 2(n + 1), no critical joint left to saturate, or a vertex whose multipliers passed "
        "the sign test within its tolerance.</p>"
    )
    return [Section("Where sns-optimal falls short of the reference", text + html_table(short))]


def build_report(results_path: str | Path, out: str | Path | None = None, sections: list[Section] = ()) -> Path:
    """Write the HTML report of ``results_path`` (``run.json`` beside it is read when there)."""
    results_path = Path(results_path)
    folder = results_path.parent
    results = pd.read_parquet(results_path)
    meta_path = folder / "run.json"
    meta = json.loads(meta_path.read_text()) if meta_path.exists() else {}
    meta.setdefault("date", "unknown")
    meta.setdefault("duration_s", "?")
    meta.setdefault("cpu", cpu_name())
    meta.setdefault("repeats", int(results["repeats"].max()) if len(results) else 0)
    meta.setdefault("parallel", "")
    meta.setdefault("settings_text", "")
    table = summary.method_summary(results)
    ratios = summary.speed_ratios(table)
    speed = [Section("Speed relative to sns-fast", html_table(ratios, float_format="{:.3g}".format))]
    speed = speed if len(ratios) else []
    sections = speed + optimal_shortfalls(results) + list(sections) + [Section(**s) for s in meta.get("sections", [])]
    gaps = summary.scale_gap_summary(results)
    per_set = [
        (name, html_table(summary.method_summary(group), formatters=_rate_formats(table)))
        for name, group in results.groupby("set", sort=False)
    ]
    env = jinja2.Environment(
        loader=jinja2.PackageLoader("sns_vs_qp.report", "templates"), autoescape=jinja2.select_autoescape(["html"])
    )
    html = env.get_template("report.html.j2").render(
        run_id=folder.name,
        meta=meta,
        versions_table=Markup(html_table(pd.Series(versions(), name="version").rename_axis("package").reset_index())),
        reference=f"{REFERENCE_METHOD} {REFERENCE_OPTIONS}",
        agree_tol=AGREE_TOL,
        shift_us=TIME_SHIFT * 1e6,
        repeat_budget_ms=f"{REPEAT_BUDGET * 1e3:g}",
        summary_table=Markup(html_table(table, formatters=_rate_formats(table))),
        per_set=[(n, Markup(t)) for n, t in per_set],
        gap_table=Markup(html_table(gaps, formatters=_rate_formats(gaps))),
        figures=figures(results),
        paper_table=Markup(paper_table(results)),
        sections=[Section(s.title, Markup(s.html)) for s in sections],
        worst=Markup(worst_cases(results, folder)),
    )
    out = Path(out) if out else folder / "report.html"
    out.write_text(html)
    return out
