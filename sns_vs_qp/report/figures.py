"""The report's figures of the benchmark results: solve times, scale gaps of the SNS
variants, their scales against the reference's, task error against direction error,
priority preservation. Each spans the page (style.PAGE_WIDTH), its legend outside its axes,
every method drawn in its family's colour and marker (style.method_style)."""

from __future__ import annotations

import numpy as np
import pandas as pd

from ..solution import NO_COMMAND
from . import summary
from .style import PAGE_WIDTH, family_legend, method_style, ordered
from .tables import svg_data_uri

#: The SNS variants whose scale gaps get a histogram.
SNS_VARIANTS = ("sns", "sns-fast", "sns-optimal", "tp-scaled")
#: Panels per row of the figures of one panel per method or per level.
COLUMNS = 4


def _pyplot():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def figures(results: pd.DataFrame) -> list[dict]:
    """The report's figures, as ``{"title", "src"}`` with an SVG data URI."""
    problems = summary.per_problem(results)
    ok = problems[~problems["status"].isin(NO_COMMAND)]
    methods = ordered(problems["method"])
    out = [{"title": "Solve-time distribution per method (box: quartiles, whiskers: p1-p99, marker: median)",
            "src": svg_data_uri(_times_figure(ok, methods))}]

    variants = [m for m in methods if m in SNS_VARIANTS]
    if variants:
        out.append({"title": "Scale gap of each SNS variant (all levels)",
                    "src": svg_data_uri(_gaps_figure(results, variants))})
        out.append({"title": "SNS scale against the reference scale, per level",
                    "src": svg_data_uri(_scales_figure(results, variants))})

    out.append({"title": "Task error against direction error, per method (every level)",
                "src": svg_data_uri(_errors_figure(results, methods))})

    rates = results.groupby(["method", "level"], sort=False)["priority_kept"].mean().unstack("level")
    rates = rates[sorted(rates.columns)]
    rates.columns = [f"level {k + 1}" for k in rates.columns]
    out.append({"title": "Priority preservation per method and level",
                "src": svg_data_uri(share_figure(rates.loc[methods], "share of problems where the lower levels did "
                                                                     "not worsen the level"))})
    return out


def _times_figure(ok: pd.DataFrame, methods: list[str]):
    plt = _pyplot()
    fig, ax = plt.subplots(figsize=(PAGE_WIDTH, 0.38 * len(methods) + 1.4), layout="constrained")
    data = [ok.loc[ok["method"] == m, "solve_time"].dropna().to_numpy() * 1e6 for m in methods]
    boxes = ax.boxplot([d if d.size else [np.nan] for d in data], orientation="horizontal", whis=(1, 99),
                       showfliers=False, patch_artist=True, medianprops={"color": "k"})
    for k, (box, method, times) in enumerate(zip(boxes["boxes"], methods, data)):
        style = method_style(method)
        box.set(facecolor=style["color"], alpha=0.6)
        if times.size:
            ax.plot(np.median(times), k + 1, ls="none", marker=style["marker"], color=style["color"], mec="k", ms=7)
    ax.set_yticks(range(1, len(methods) + 1), methods)
    ax.invert_yaxis()
    ax.set_xscale("log")
    ax.set_xlabel("solve time [us]")
    ax.grid(True, axis="x", which="both", lw=0.3, alpha=0.5)
    family_legend(fig, methods)
    return fig


def _panels(count: int, height: float, **kw):
    """A figure of ``count`` panels, :data:`COLUMNS` per row, spanning the page; the unused
    axes hidden."""
    plt = _pyplot()
    columns = min(COLUMNS, count)
    rows = -(-count // columns)
    fig, axes = plt.subplots(rows, columns, figsize=(PAGE_WIDTH, height * rows + 0.8), squeeze=False,
                             layout="constrained", **kw)
    for ax in axes.flat[count:]:
        ax.set_visible(False)
    return fig, axes


def _gaps_figure(results: pd.DataFrame, variants: list[str]):
    fig, axes = _panels(len(variants), 3.0, sharey=True)
    for ax, m in zip(axes.flat, variants):
        gaps = results.loc[results["method"] == m, "scale_gap"].to_numpy()
        ax.hist(gaps, bins=40, range=(-1, 1), log=True, color=method_style(m)["color"])
        ax.set_title(m)
        ax.set_xlabel("scale - reference scale")
    for ax in axes[:, 0]:
        ax.set_ylabel("levels")
    return fig


def _scales_figure(results: pd.DataFrame, variants: list[str]):
    levels = sorted(results["level"].unique())
    fig, axes = _panels(len(levels), 3.2, sharex=True, sharey=True)
    for ax, k in zip(axes.flat, levels):
        for m in variants:
            rows = results[(results["method"] == m) & (results["level"] == k)]
            style = method_style(m)
            ax.scatter(rows["reference_scale"], rows["scale"], s=14, alpha=0.5, label=m, color=style["color"],
                       marker=style["marker"], rasterized=True)
        ax.plot([0, 1], [0, 1], color="k", lw=0.8)
        ax.set_title(f"level {k + 1}")
        ax.set_xlabel("reference scale")
    for ax in axes[:, 0]:
        ax.set_ylabel("method scale")
    handles, labels = axes.flat[0].get_legend_handles_labels()
    fig.legend(handles, labels, loc="outside lower center", ncol=len(variants), markerscale=1.5, frameon=False)
    return fig


#: The smallest task error drawn (an error of 0 is drawn there, on the log axis).
ERROR_FLOOR = 1e-16


def _errors_figure(results: pd.DataFrame, methods: list[str]):
    """One panel per method: each answered level as a point (task error, direction error),
    the two axes the least-squares and the scaling families aim at."""
    from matplotlib.ticker import LogLocator

    fig, axes = _panels(len(methods), 2.6, sharex=True, sharey=True)
    answered = results[~results["status"].isin(NO_COMMAND)]
    for ax, method in zip(axes.flat, methods):
        rows = answered[answered["method"] == method]
        style = method_style(method)
        ax.scatter(np.maximum(rows["task_error"], ERROR_FLOOR), rows["direction_error"], s=10, alpha=0.4,
                   color=style["color"], marker=style["marker"], rasterized=True)
        ax.set_xscale("log")
        ax.xaxis.set_major_locator(LogLocator(numticks=5))
        ax.set_title(method)
    columns = axes.shape[1]
    for k, ax in enumerate(axes.flat[:len(methods)]):
        if k + columns >= len(methods):  # the lowest panel of its column
            ax.set_xlabel("task error")
            ax.xaxis.set_tick_params(labelbottom=True)
    for ax in axes[:, 0]:
        ax.set_ylabel("direction error [rad]")
    family_legend(fig, methods)
    return fig


def share_figure(shares: pd.DataFrame, xlabel: str):
    """One panel per column of ``shares`` (a share in [0, 1] per method, its index), each a
    bar per method in its family's colour."""
    fig, axes = _panels(len(shares.columns), 0.3 * len(shares) + 0.9, sharey=True)
    methods = list(shares.index)
    for ax, column in zip(axes.flat, shares.columns):
        ax.barh(range(len(methods)), shares[column].to_numpy(dtype=float),
                color=[method_style(m)["color"] for m in methods])
        ax.set_xlim(0, 1.0)
        ax.set_title(column)
        ax.grid(True, axis="x", lw=0.3, alpha=0.5)
    for ax in axes[:, 0]:
        ax.set_yticks(range(len(methods)), methods)
    axes.flat[0].invert_yaxis()
    fig.supxlabel(xlabel)
    family_legend(fig, methods, below=False)
    return fig


def verdict_figure(table: pd.DataFrame):
    """The verdict's trade-off (:func:`~sns_vs_qp.report.summary.verdict`): one panel per group,
    each method's call p99 against its agreement with the reference, the period as a line, the
    pick ringed."""
    groups = list(dict.fromkeys(zip(table["group"], table["size"])))
    fig, axes = _panels(len(groups), 2.6, sharey=True)
    for ax, (group, size) in zip(axes.flat, groups):
        members = table[(table["group"] == group) & (table["size"] == size)]
        for _, row in members.iterrows():
            style = method_style(row["method"])
            ax.scatter(row["call_p99_us"], row["agree_rate"], color=style["color"], marker=style["marker"], s=28,
                       alpha=1.0 if row["fits"] else 0.35)
            if row["rank"] == 1:
                ax.scatter(row["call_p99_us"], row["agree_rate"], s=160, facecolors="none", edgecolors="black")
        ax.axvline(summary.PERIOD * 1e6, color="grey", lw=0.8, ls="--")
        ax.set_xscale("log")
        ax.xaxis.set_minor_formatter("")  # a panel spanning less than a decade labels no minor ticks
        ax.set_title(f"{group}, {size}", fontsize=9)
        ax.grid(True, lw=0.3, alpha=0.5)
    fig.supxlabel(f"whole call p{summary.VERDICT_PERCENTILE} [us] (dashed: the period; faded: does not fit)")
    fig.supylabel("agreement with the reference")
    family_legend(fig, ordered(table["method"]), below=False)
    return fig
