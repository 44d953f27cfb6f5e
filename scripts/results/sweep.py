"""docs/results/sweep.md and sweep-time-against-n.svg: the full sweep (``python -m sns_vs_qp
sweep``), its time-against-n figure copied from its folder, the ratios ``sns-fast / daqp-hier``
and the fitted exponents from its results, and how long the sweep takes."""

from __future__ import annotations

import re
import shutil

import numpy as np
import pandas as pd

from sns_vs_qp.report.sweep import CROSSING, TIME_FIGURE_FILE, read_sweep
from sns_vs_qp.report.sweep_summary import curves, exponents, ratio_table

from .common import Context, run_package, table, us

NAME, TITLE = "sweep", "The full sweep"
FIGURE = "sweep-time-against-n.svg"
#: The third column of times beside the two compared.
THIRD = "qp-cascade[quadprog]"


def _sweep(ctx: Context, quick: bool) -> tuple:
    folder = ctx.scratch / ("sweep-quick" if quick else "sweep")
    done = run_package(["sweep", *(["--quick"] if quick else []), "--no-progress", "--out", str(folder)])
    took = float(re.search(r"took ([0-9.]+) s", done["stdout"]).group(1))
    return folder, took, read_sweep(folder)


def _times(curve: pd.DataFrame, first: str, second: str) -> pd.DataFrame:
    """Per point of a source of its own (axis ``source``): the median own times of the methods
    compared and of :data:`THIRD`, and the ratio, as ``ratio_table`` gives them on the n axis."""
    own = curve[(curve["axis"] == "source") & ~curve["cut"]]
    wide = own.pivot_table(index=["source", "n"], columns="method", values="median_us", sort=False)
    if first not in wide.columns or second not in wide.columns:
        return pd.DataFrame(columns=["source", "n", f"{first}_us", f"{second}_us", "ratio"])
    out = wide[[first, second]].dropna().reset_index()
    out.columns = ["source", "n", f"{first}_us", f"{second}_us"]
    return out.assign(ratio=out[f"{first}_us"] / out[f"{second}_us"])


def ratio_section(sweep) -> str:
    curve = curves(sweep.results, sweep.points)
    first, second = CROSSING
    order = {source: k for k, source in enumerate(dict.fromkeys(p["source"] for p in sweep.points))}
    ratios = pd.concat([ratio_table(curve, first, second), _times(curve, first, second)], ignore_index=True)
    ratios = ratios.sort_values(["source", "n"], key=lambda c: c.map(order) if c.name == "source" else c,
                                kind="stable")
    along = curve[curve["axis"].isin(["n", "source"]) & ~curve["cut"] & (curve["method"] == THIRD)]
    third = {(r["source"], r["n"]): r["median_us"] for _, r in along.iterrows()}
    rows = [[r["source"], f"{r['n']:g}", us(r[f"{first}_us"]), us(r[f"{second}_us"]), f"{r['ratio']:.3g}",
             us(third[r["source"], r["n"]]) if (r["source"], r["n"]) in third else "-"] for _, r in ratios.iterrows()]
    fits = exponents(curve)
    wide = fits.pivot_table(index="method", columns="source", values="exponent", aggfunc="first", sort=False)
    fit_rows = [[f"`{method}`", *(f"{v:.2f}" if np.isfinite(v) else "-" for v in row)]
                for method, row in wide.iterrows()]
    sizes = {s: ", ".join(f"{n:g}" for n in sorted(g["n"].unique()))
             for s, g in curve[curve["axis"] == "n"].groupby("source", sort=False)}
    random = ratios[ratios["source"] == "random stacks"]["ratio"]
    robots = ratios[ratios["source"] != "random stacks"]["ratio"]
    read = [f"on the random stacks `{first} / {second}` is {random.min():.2f} to {random.max():.2f}"] if len(random) \
        else []
    if len(robots):
        read.append(f"on the robots' stacks {robots.min():.3g} to {robots.max():.3g} (`{first}` ahead at "
                    f"{int((robots < 1).sum())} of the {len(robots)} points, by up to {1 / robots.min():.3g} x)")
    cut = curve[curve["cut"]]
    return "\n".join([
        f"Median own solve times [us] on the n axis and of the sources of their own (robots), and the ratio "
        f"`{first} / {second}` (`report.sweep_summary.ratio_table`), at the points where no call of either was "
        f"cut; and `{THIRD}`'s:\n",
        table(["point", "n", f"`{first}`", f"`{second}`", "ratio", f"`{THIRD}`"], rows),
        "\nRead: " + "; ".join(read) + "." if read else "",
        "\nThe exponent p of `t = c n^p` fitted to each method's median own time over the points not cut "
        "(`report.sweep_summary.exponents`), per source (its n):\n",
        table(["method", *(f"{s} (n = {sizes[s]})" for s in wide.columns)], fit_rows),
        f"\nCalls cut by the runner's time limit: {len(cut)} points"
        + (" (" + ", ".join(f"`{r['method']}` at n = {r['n']:g}, {r['source']}" for _, r in cut.iterrows()) + ")"
           if len(cut) else "") + ".",
    ])


def _yardstick(sweep) -> str:
    return f"{np.median(sweep.results['yardstick_time']) * 1e6:.0f} us"


def make(ctx: Context) -> None:
    runs = []
    if not ctx.quick:
        runs.append(("`python -m sns_vs_qp sweep`", " (the full grid)", *_sweep(ctx, False)))
    runs.append(("`python -m sns_vs_qp sweep --quick`", " alone (workers started cold)", *_sweep(ctx, True)))
    shown, _, folder, _, sweep = runs[0]
    shutil.copyfile(folder / TIME_FIGURE_FILE, ctx.out / FIGURE)
    points = pd.DataFrame(sweep.points)
    ctx.write(NAME, TITLE, [
        f"Made by {shown} (`--no-progress`, into a scratch folder): the figure is the sweep folder's "
        f"`{TIME_FIGURE_FILE}`, copied here; the tables are read from its `results.parquet` and `run.json`. "
        f"{len(points)} points, {sweep.results['problem'].nunique():,} problems.",
        f"![Median own solve time against n]({FIGURE})",
        ratio_section(sweep),
        "## How long the sweep takes\n\n" + table(
            ["command", "took", "yardstick (the workers')"],
            [[words + note, f"{took:.1f} s", _yardstick(s)] for words, note, _, took, s in runs]),
        "The cold start of a worker (importing every backend, loading `sns-fast`'s compiled kernel) is much of "
        "`sweep --quick` alone; inside `run` the sweep reuses the run's workers.",
    ])
