"""The report's figures of the benchmark results: solve times, scale gaps of the SNS
variants, their scales against the reference's, task error against direction error,
priority preservation."""

from __future__ import annotations

import numpy as np
import pandas as pd

from ..solution import NO_COMMAND
from . import summary
from .tables import svg_data_uri

#: The SNS variants whose scale gaps get a histogram.
SNS_VARIANTS = ("sns", "sns-fast", "sns-optimal", "tp-scaled")


def figures(results: pd.DataFrame) -> list[dict]:
    """The report's figures, as ``{"title", "src"}`` with an SVG data URI."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    problems = summary.per_problem(results)
    ok = problems[~problems["status"].isin(NO_COMMAND)]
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

    out.append({"title": "Task error against direction error, per method (every level; colours: sets)",
                "src": svg_data_uri(_errors_figure(results, methods))})

    rates = results.groupby(["method", "level"], sort=False)["priority_kept"].mean().unstack("level")
    fig, ax = plt.subplots(figsize=(7, 0.35 * len(methods) + 1.2))
    rates.loc[methods].plot.barh(ax=ax, width=0.8)
    ax.set_xlim(0, 1.0)
    ax.set_xlabel("share of problems where the lower levels did not worsen the level")
    ax.legend([f"level {k + 1}" for k in rates.columns], fontsize=7, loc="lower left")
    out.append({"title": "Priority preservation per method", "src": svg_data_uri(fig)})
    return out


#: The smallest task error drawn (an error of 0 is drawn there, on the log axis).
ERROR_FLOOR = 1e-16


def _errors_figure(results: pd.DataFrame, methods: list[str]):
    """One panel per method: each answered level as a point (task error, direction error),
    the two axes the least-squares and the scaling families aim at."""
    import matplotlib.pyplot as plt

    columns = 4
    rows_of_panels = -(-len(methods) // columns)
    fig, axes = plt.subplots(rows_of_panels, columns, figsize=(3.0 * columns, 2.6 * rows_of_panels), squeeze=False,
                             sharex=True, sharey=True)
    answered = results[~results["status"].isin(NO_COMMAND)]
    sets = list(dict.fromkeys(results["set"]))
    for ax, method in zip(axes.flat, methods):
        for name in sets:
            rows = answered[(answered["method"] == method) & (answered["set"] == name)]
            ax.scatter(np.maximum(rows["task_error"], ERROR_FLOOR), rows["direction_error"], s=4, alpha=0.4,
                       label=name, rasterized=True)
        ax.set_xscale("log")
        ax.set_title(method, fontsize=8)
    for ax in axes.flat[len(methods):]:
        ax.set_visible(False)
    for ax in axes[-1]:
        ax.set_xlabel("task error")
    for ax in axes[:, 0]:
        ax.set_ylabel("direction error [rad]")
    axes[0][0].legend(fontsize=6, markerscale=2)
    return fig
