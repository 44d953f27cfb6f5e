"""The sweep's part of the report (docs/sweep.md): the rows the verdict reads, and the
section: time against n per method (log-log, fitted exponents, crossovers), scale gap and
agreement against n, priority kept against the number of levels, the other axes, the hosts.
Read from a sweep folder alone (its ``results.parquet`` and ``run.json``)."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd

from . import summary, sweep_summary
from .figures import share_figure
from .read import read_meta, read_results
from .style import PAGE_WIDTH, method_style, ordered
from .tables import html_table, matrix_html, svg_bytes, svg_uri

#: The two methods whose crossover the section gives.
CROSSING = ("sns-fast", "daqp-hier")
#: The file the time-against-n figure is also written to, in the sweep folder.
TIME_FIGURE_FILE = "time-against-n.svg"
#: The smallest mean ``|lexicographic gap|`` drawn (a gap of 0 is drawn there, on the log axis).
GAP_FLOOR = 1e-12


@dataclass
class Sweep:
    """A sweep folder read: its results, its run.json and its grid's points."""

    folder: Path
    results: pd.DataFrame
    meta: dict

    @property
    def points(self) -> list[dict]:
        return self.meta["sweep"]["points"]


def is_sweep(meta: dict) -> bool:
    """Whether run.json ``meta`` is a sweep's."""
    return isinstance(meta.get("sweep"), dict)


def read_sweep(folder: Path) -> Sweep | None:
    """The sweep folder ``folder`` (checked: report/read.py), or None when it holds no sweep."""
    if not (folder / "results.parquet").exists():
        return None
    meta = read_meta(folder)
    if not is_sweep(meta):
        return None
    return Sweep(folder, read_results(folder / "results.parquet"), meta)


def verdict_rows(sweep: Sweep) -> pd.DataFrame:
    """The sweep's rows the verdict reads, in the grid's order: the points on the n axis and
    those of a source of their own, each with its ``group`` (the source) and ``size``."""
    order = [p for p in sweep.points if p["axis"] in ("n", "source")]
    frames = []
    for point in order:
        rows = sweep.results[sweep.results["set"] == point["label"]]
        size = f"n = {point['value']:g}" if point["axis"] == "n" else summary.size_text(rows["n"])
        frames.append(rows.assign(group=point["source"], size=size))
    return pd.concat(frames, ignore_index=True) if frames else sweep.results.iloc[:0].assign(group="", size="")


def _n_axis(ax, n: pd.Series) -> None:
    """The x axis of joints n (log scale set), ticked at the swept n, not at powers of ten."""
    sizes = sorted(n.unique())
    ax.set_xticks(sizes, [f"{v:g}" for v in sizes])
    ax.set_xticks([], minor=True)
    ax.set_xlabel("joints n")


def _time_figure(table: pd.DataFrame, fits: pd.DataFrame):
    """One panel per source of the n axis, one above the other, each with its legend (the
    methods and their fitted exponents) on its right."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    along = table[table["axis"] == "n"]
    sources = list(dict.fromkeys(along["source"]))
    fig, axes = plt.subplots(max(1, len(sources)), 1, figsize=(PAGE_WIDTH, 5.0 * max(1, len(sources))),
                             squeeze=False, layout="constrained")
    exponent = {(r["source"], r["method"]): r["exponent"] for _, r in fits.iterrows()}
    for ax, source in zip(axes[:, 0], sources):
        curves = along[along["source"] == source]
        for method in ordered(curves["method"]):
            curve = curves[curves["method"] == method].sort_values("n")
            style = method_style(method)
            p = exponent.get((source, method), np.nan)
            label = f"{method} (n^{p:.2f})" if np.isfinite(p) else method
            kept = curve[~curve["cut"]]
            ax.plot(kept["n"], kept["median_us"], label=label, ms=5, lw=1.2, **style)
            cut = curve[curve["cut"]]
            if len(cut):
                ax.plot(cut["n"], cut["median_us"], ls="none", mfc="none", ms=9,
                        **{k: v for k, v in style.items() if k != "ls"})
        ax.set_xscale("log")
        ax.set_yscale("log")
        _n_axis(ax, curves["n"])
        ax.set_ylabel("median own solve time [us]")
        ax.set_title(f"{source} (hollow: cut by the time limit, not fitted)")
        ax.grid(True, which="both", lw=0.3, alpha=0.5)
        ax.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), title="method (fitted exponent)")
    return fig


def _quality_figure(table: pd.DataFrame):
    """Per source of the n axis, a row: the share agreeing with the reference, and the mean
    lexicographic scale gap, against n; one legend of the methods on the right."""
    import matplotlib.pyplot as plt

    along = table[table["axis"] == "n"]
    sources = list(dict.fromkeys(along["source"]))
    fig, axes = plt.subplots(max(1, len(sources)), 2, figsize=(PAGE_WIDTH, 3.8 * max(1, len(sources)) + 0.4),
                             squeeze=False, layout="constrained")
    for row, source in zip(axes, sources):
        curves = along[along["source"] == source]
        for method in ordered(curves["method"]):
            curve = curves[curves["method"] == method].sort_values("n")
            style = {**method_style(method), "ms": 5, "lw": 1.0}
            row[0].plot(curve["n"], curve["agree_rate"], label=method, **style)
            row[1].plot(curve["n"], np.maximum(curve["mean_abs_lex_gap"], GAP_FLOOR), **style)
        row[0].set_ylabel("share agreeing with the reference")
        row[0].set_ylim(-0.02, 1.02)
        row[1].set_ylabel(f"mean |lexicographic scale gap|\n(0 drawn at {GAP_FLOOR:g})")
        row[1].set_yscale("log")
        for ax in row:
            ax.set_xscale("log")
            _n_axis(ax, curves["n"])
            ax.set_title(source)
            ax.grid(True, which="both", lw=0.3, alpha=0.5)
    handles = {label: handle for ax in axes[:, 0] for handle, label in zip(*ax.get_legend_handles_labels())}
    fig.legend(handles.values(), handles.keys(), loc="outside right upper", title="method")
    return fig


def exponent_matrix(fits: pd.DataFrame, table: pd.DataFrame) -> str:
    """:func:`~sns_vs_qp.report.sweep_summary.exponents` as a matrix: a row per method, a column per source
    headed by its n (of :func:`~sns_vs_qp.report.sweep_summary.curves` ``table``), each cell the exponent ('-'
    with fewer than two n), the n fitted when they are not all the source's, and the n cut
    by the time limit (highlighted)."""
    if fits.empty:
        return ""
    along = table[table["axis"] == "n"]
    sizes = {s: ", ".join(f"{n:g}" for n in sorted(g["n"].unique())) for s, g in along.groupby("source", sort=False)}

    def text(row) -> str:
        notes = ([f"fitted n = {row['n_fitted']}"] if row["n_fitted"] != sizes[row["source"]] else []) + (
            [f"cut n = {row['cut']}"] if row["cut"] else [])
        return _fmt(row["exponent"], "{:.2f}") + (f" ({'; '.join(notes)})" if notes else "")

    cells = fits.assign(text=fits.apply(text, axis=1), flag=fits["cut"] != "",
                        column=[f"{s} (n = {sizes[s]})" for s in fits["source"]])
    return matrix_html(cells, "method", "column", corner="method \\ source")


def _fmt(value, form: str = "{:.3g}") -> str:
    return "-" if value is None or (isinstance(value, float) and not np.isfinite(value)) else form.format(value)


def sweep_section(sweep: Sweep) -> dict:
    """What the template shows of the sweep (templates/_sweep.html.j2): the figures (SVG),
    the tables (HTML), the crossovers and the settings; the time-against-n figure is also
    written to :data:`TIME_FIGURE_FILE` in the sweep folder."""
    table = sweep_summary.curves(sweep.results, sweep.points)
    fits = sweep_summary.exponents(table)
    first, second = CROSSING
    ratios = sweep_summary.ratio_table(table, first, second)
    crossings = sweep_summary.crossover_table(table, first, second)
    levels = sweep_summary.priority_by_levels(sweep.results, sweep.points)
    time_svg = svg_bytes(_time_figure(table, fits))
    (sweep.folder / TIME_FIGURE_FILE).write_bytes(time_svg)
    figures = [{"title": "Median own solve time against n, per method (log-log; exponent fitted over the points "
                         "not cut)", "src": svg_uri(time_svg)},
               {"title": "Agreement with the reference and scale gap against n",
                "src": svg_uri(svg_bytes(_quality_figure(table)))}]
    if len(levels):
        shares = levels.set_index("method").loc[ordered(levels["method"])]
        figures.append({"title": "Priority kept against the number of levels (random stacks, every point)",
                        "src": svg_uri(svg_bytes(share_figure(shares, "share of problems where every level kept its "
                                                                      "priority")))})
    others = table[~table["axis"].isin(["n"])]
    wide = others.pivot_table(index=["axis", "value", "source"], columns="method", values="median_us", sort=False)
    agree = others.pivot_table(index=["axis", "value", "source"], columns="method", values="agree_rate", sort=False)
    hosts = sweep.results.groupby("host", sort=False).agg(rows=("host", "size"), yardstick_us=(
        "yardstick_time", lambda t: np.median(t) * 1e6)).reset_index()
    cut = table[table["cut"]]
    crossing_text = [{"source": r["source"], "n_range": r["n_range"],
                      "text": ", ".join(f"n = {x:.0f}" for x in r["crossovers"]) or "none"}
                     for _, r in crossings.iterrows()]
    return {
        "settings_text": sweep.meta.get("settings_text", ""),
        "slow": sweep.meta["sweep"].get("slow", []),
        "subset": [p for p in sweep.points if p["methods"] == "slow"],
        "figures": figures,
        "crossing": CROSSING,
        "crossings": crossing_text,
        "exponents": exponent_matrix(fits, table),
        "ratios": html_table(ratios, formatters={c: _fmt for c in ratios.columns if c not in ("source",)}),
        "levels": html_table(levels, float_format="{:.3f}".format) if len(levels) else "",
        "others": html_table(wide.reset_index(), float_format="{:.1f}".format) if len(wide) else "",
        "others_agree": html_table(agree.reset_index(), float_format="{:.3f}".format) if len(agree) else "",
        "cut": html_table(cut[["source", "axis", "value", "method", "problems"]]) if len(cut) else "",
        "hosts": html_table(hosts, float_format="{:.2f}".format),
        "curves": html_table(table[table["axis"] == "n"].drop(columns=["axis"]), float_format="{:.3g}".format),
    }
