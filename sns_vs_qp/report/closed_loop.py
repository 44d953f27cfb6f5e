"""The report's closed-loop sections, Table I and Figs. 1-4 of Sect. VII, drawn from the
files a run wrote under ``closed_loop/`` (numbers first, :func:`table_one_html`; pictures
after, :func:`figures`), and the settings recorded in ``run.json``."""

from __future__ import annotations

import html
from pathlib import Path

import numpy as np
import pandas as pd

from .style import PAGE_WIDTH, method_style
from .tables import Section, html_table, svg_data_uri

#: Table I's columns as printed: the paper's name and unit.
TABLE_I_LABELS = {"T_tot": "T_tot [s]", "mean_direction_error": "mean e_d [rad]",
                  "mean_elbow_speed": "mean |xdot_el| [m/s]", "mean_abs_x2": "mean |x2| [m]"}
#: The run's other columns as printed.
OTHER_LABELS = {"finished": "finished", "max_bound_violation": "max violation", "clipped_steps": "clipped",
                "failed_steps": "failed", "solve_time_median_us": "solve median [us]",
                "real_time_factor": "real-time factor"}
#: Samples per plotted point (the SVGs stay small).
PLOT_STRIDE = 5
#: Figs. 1-4: caption, scenarios (the first drawn with a red elbow in the 3D view when two),
#: the column plotted over time under the direction error, its label.
LAYOUT = (
    ("Fig. 1: S1, pseudoinverse + standard task scaling", ("S1",), "scale_1", "scale s_1"),
    ("Fig. 2: S2, SNS without (red) and with (blue) self-motion damping", ("S2", "S2-damp"), "elbow_speed",
     "|xdot_el| [m/s]"),
    ("Fig. 3: S3, two tasks, task priority + standard task scaling", ("S3",), "elbow_y", "x2 [m]"),
    ("Fig. 4: S4, two tasks, SNS", ("S4",), "elbow_y", "x2 [m]"),
)


def read_closed_loop(folder: Path) -> tuple[pd.DataFrame, pd.DataFrame, pd.DataFrame] | None:
    """``(table, trajectories, targets)`` from ``folder/closed_loop``, or None when the run had none."""
    base = folder / "closed_loop"
    names = ("table_one", "trajectories", "targets")
    if not all((base / f"{name}.parquet").exists() for name in names):
        return None
    return tuple(pd.read_parquet(base / f"{name}.parquet") for name in names)


def side_by_side(table: pd.DataFrame) -> pd.DataFrame:
    """Table I as printed: for each scenario, the paper's row (Table I), then its runs, each
    labelled with its preset and the settings that differ from the paper's, then the run's
    other numbers."""
    rows = []
    for name, runs in table.groupby("scenario", sort=False):
        first = runs.iloc[0]
        rows.append({"scenario": name, "preset": "Table I", "settings": "the paper's",
                     "method": first["method"] if first["role"] == "paper" else "",
                     **{label: first[f"{key}_paper"] for key, label in TABLE_I_LABELS.items()}})
        for _, run in runs.iterrows():
            rows.append({"scenario": name, **{key: run[key] for key in ("preset", "settings", "method")},
                         **{label: run[key] for key, label in TABLE_I_LABELS.items()},
                         **{label: run[key] for key, label in OTHER_LABELS.items()}})
    columns = ["scenario", "preset", "settings", "method", *TABLE_I_LABELS.values(), *OTHER_LABELS.values()]
    return pd.DataFrame(rows, columns=columns)


def _formats(frame: pd.DataFrame) -> dict:
    fmt = {}
    for column in frame.columns:
        if column.startswith("T_tot"):
            fmt[column] = "{:.3f}".format
        elif column.startswith("mean") or column == "max violation":
            fmt[column] = "{:.3g}".format
        elif column in ("solve median [us]", "real-time factor"):
            fmt[column] = "{:.1f}".format
    return fmt


def choices(meta: dict) -> str:
    """The settings of the runs (from ``run.json``), as the paragraph above the table."""
    s, presets = meta["presets"]["paper"], meta["presets"]
    calibrated = presets.get("paper-calibrated")
    text = (
        f"T = {s['T'] * 1e3:g} ms, k_P = {s['k_P']:g}, k_D = {s['k_D']:g}, k_d = {s['k_d']:g}, k_e = {s['k_e']:g} "
        f"(the paper's). Preset paper (as stated): the paper's placement and limits, with the choices it leaves "
        f"open (sns_vs_qp.closed_loop.scenarios.Settings, docs/closed_loop.md): vertices from the top one, "
        f"clockwise seen from +X; vertex tolerance epsilon = {s['epsilon'] * 100:g} cm (the lower-left vertex is "
        f"2.3 cm out of the model's reach); the first leg from q(0) is driven by the same law and counted in "
        f"T_tot; the velocity of the current sample in eqs. (15)-(16); a run ends at its last point or at "
        f"{s['max_time']:g} s (then not finished, T_tot empty); no as-stated run finishes in 8 s "
        f"(docs/closed_loop.md), and here they stop at {meta['as_stated_horizon']:g} s (their means are over "
        f"that). sns-optimal's answers run the scenarios the paper drives with SNS, as sns-fast[optimal]: "
        f"sns-fast with optimal=True, sns-optimal's vertex step compiled (the same answers per sample). "
    )
    if calibrated is not None:
        dy, dz = calibrated["hexagon_shift"]
        text += (
            f"Preset paper-calibrated, the nearest setting the model can follow (docs/closed_loop.md, the study): "
            f"the hexagon moved by (0, {dy * 100:g}, {dz * 100:g}) cm, epsilon = {calibrated['epsilon'] * 100:g} cm, "
            f"A_max times {calibrated['a_max_factor']:.4g}; Figs. 1-4 are drawn from it. "
        )
    text += (
        "sns-fast stands for sns (the same answers per sample; the closed loop amplifies their round-off into "
        "other trajectories, docs/closed_loop.md). The hardware clips every command to the box of eq. (7); max "
        "violation is the largest excess of the joint range [rad], velocity [rad/s] or acceleration [rad/s^2] "
        "limits the method's own commands ask for. Real-time factor: simulated time over the wall time of the "
        "whole loop (model, box, problem, solve)."
    )
    return html.escape(text)


def table_one_html(table: pd.DataFrame, meta: dict) -> str:
    """The Table I section's body: the settings, then the table."""
    printed = side_by_side(table)
    missing = "" if meta.get("qp_registered", True) else (
        "<p class='warning'>qp-cascade is not registered: the table has the paper's methods only.</p>")
    text = f"<p>{choices(meta)}</p>" if "presets" in meta else ""
    return missing + text + html_table(printed, formatters=_formats(printed))


def _plot_path(ax, run: pd.DataFrame, points: pd.DataFrame, elbow_colour: str, label: str) -> None:
    tr = run.iloc[::PLOT_STRIDE]
    ax.plot(tr["ee_x"], tr["ee_y"], tr["ee_z"], color="k", lw=0.8)
    ax.plot(tr["elbow_x"], tr["elbow_y"], tr["elbow_z"], color=elbow_colour, lw=0.8, label=label)
    xyz = points[["x", "y", "z"]].to_numpy()
    closed = np.vstack([xyz, xyz[:1]])
    ax.plot(closed[:, 0], closed[:, 1], closed[:, 2], "o", color="grey", ms=3)
    ax.set_xlabel("X [m]")
    ax.set_ylabel("Y [m]")
    ax.set_zlabel("Z [m]")


def _plot_time(ax, runs: list[tuple[str, str, pd.DataFrame]], column: str, ylabel: str, named: bool) -> None:
    """``column`` over time, a line per run in its method's colour and marker (a line style
    per run, for two scenarios of one method)."""
    for (scenario, method, run), ls in zip(runs, ("-", "--", "-.", ":", (0, (5, 1, 1, 1)), (0, (1, 1)))):
        tr = run.iloc[::PLOT_STRIDE]
        style = {**method_style(method), "ls": ls}
        ax.plot(tr["t"], tr[column], lw=1.0, ms=5, markevery=max(1, len(tr) // 10),
                label=f"{scenario} {method}" if named else method, **style)
    ax.set_ylabel(ylabel)
    ax.grid(True, lw=0.3, alpha=0.5)


def figures(table: pd.DataFrame, trajectories: pd.DataFrame, targets: pd.DataFrame,
            preset: str = "paper-calibrated") -> list[tuple[str, str]]:
    """Figs. 1-4 of the paper from the runs of ``preset`` (those ``trajectories`` holds), as
    ``(caption, SVG data URI)``.

    Left, the 3D paths of the end effector (black) and the elbow (blue; Fig. 2: red without
    damping) under the paper's method; right, over time for every controller of the
    scenario, the direction error (eq. 17) and the primary task's scale (Fig. 1), the elbow
    speed (Fig. 2) or the elbow's y, x2 (Figs. 3-4).
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    by_run = {key: run for key, run in trajectories.groupby(["scenario", "method"], sort=False)}
    table = table[table["preset"] == preset]
    out = []
    for caption, names, column, ylabel in LAYOUT:
        rows = table[table["scenario"].isin(names)]
        if set(rows["scenario"]) != set(names):
            continue
        fig = plt.figure(figsize=(PAGE_WIDTH, 5.5))
        grid = fig.add_gridspec(2, 2, width_ratios=(1.0, 1.2), left=0.0, right=0.78, wspace=0.35, hspace=0.08)
        ax3d = fig.add_subplot(grid[:, 0], projection="3d")
        for name, colour in zip(names[::-1], ("b", "r")):
            paper = rows[(rows["scenario"] == name) & (rows["role"] == "paper")].iloc[0]
            _plot_path(ax3d, by_run[(name, paper["method"])], targets[targets["scenario"] == name], colour,
                       f"elbow, {name}")
        ax3d.legend()
        top = fig.add_subplot(grid[0, 1])
        bottom = fig.add_subplot(grid[1, 1], sharex=top)
        top.tick_params(labelbottom=False)
        group = [(r["scenario"], r["method"], by_run[(r["scenario"], r["method"])]) for _, r in rows.iterrows()]
        _plot_time(top, group, "e_d", "e_d [rad]", len(names) > 1)
        _plot_time(bottom, group, column, ylabel, len(names) > 1)
        bottom.set_xlabel("t [s]")
        top.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0))
        out.append((f"{caption} (preset {preset})", svg_data_uri(fig)))
    return out


def closed_loop_sections(folder: Path, meta: dict) -> list[Section]:
    """Table I side by side (and its settings), then Figs. 1-4; none when the run had no closed loop."""
    found = read_closed_loop(folder)
    if found is None:
        return []
    table, runs, points = found
    pictures = "".join(
        f"<figure><img src='{src}' alt='{html.escape(caption)}'><figcaption>{html.escape(caption)}</figcaption>"
        f"</figure>"
        for caption, src in figures(table, runs, points, meta.get("figure_preset", "paper-calibrated"))
    )
    return [Section("Closed loop: Table I of Sect. VII, the paper's rows, ours as stated and calibrated",
                    table_one_html(table, meta)),
            Section("Closed loop: Figs. 1-4", pictures)]
