"""The report's closed-loop sections, Table I and Figs. 1-4 of Sect. VII, drawn from the
files a run wrote under ``closed_loop/`` (numbers first, :func:`table_one_html`; pictures
after, :func:`figures`), and the settings recorded in ``run.json``."""

from __future__ import annotations

import html
from pathlib import Path

import numpy as np
import pandas as pd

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
    """Table I as printed: each of the paper's columns beside ours, then the run's other numbers."""
    out = table[["scenario", "method"]].copy()
    for key, label in TABLE_I_LABELS.items():
        out[label] = table[key]
        out[f"{label} (paper)"] = table[f"{key}_paper"]
    for key, label in OTHER_LABELS.items():
        out[label] = table[key]
    return out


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


def choices(settings: dict) -> str:
    """The settings of the runs (from ``run.json``), as the paragraph above the table."""
    s = settings
    return html.escape(
        f"T = {s['T'] * 1e3:g} ms, k_P = {s['k_P']:g}, k_D = {s['k_D']:g}, k_d = {s['k_d']:g}, k_e = {s['k_e']:g} "
        f"(the paper's). Open choices (sns_vs_qp.closed_loop.scenarios.Settings, docs/closed_loop.md): vertices "
        f"from the top one, clockwise seen from +X; vertex tolerance epsilon = {s['epsilon'] * 100:g} cm (the "
        f"lower-left vertex is 2.3 cm out of the model's reach); the first leg from q(0) is driven by the same law "
        f"and counted in T_tot; the velocity of the current sample in eqs. (15)-(16); a run ends at its last point "
        f"or at {s['max_time']:g} s (then not finished, T_tot empty). The hardware clips every command to the box "
        f"of eq. (7); max violation is the largest excess of the joint range [rad], velocity [rad/s] or "
        f"acceleration [rad/s^2] limits the method's own commands ask for. Real-time factor: simulated time over "
        f"the wall time of the whole loop (model, box, problem, solve)."
    )


def table_one_html(table: pd.DataFrame, meta: dict) -> str:
    """The Table I section's body: the settings, then the table."""
    printed = side_by_side(table)
    missing = "" if meta.get("qp_registered", True) else (
        "<p class='warning'>qp-cascade is not registered: the table has the paper's methods only.</p>")
    text = f"<p>{choices(meta['settings'])}</p>" if "settings" in meta else ""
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
    for (scenario, method, run), style in zip(runs, ("-", "--", "-.", ":")):
        tr = run.iloc[::PLOT_STRIDE]
        ax.plot(tr["t"], tr[column], style, lw=0.8, label=f"{scenario} {method}" if named else method)
    ax.set_ylabel(ylabel)
    ax.legend(fontsize=7)


def figures(table: pd.DataFrame, trajectories: pd.DataFrame, targets: pd.DataFrame) -> list[tuple[str, str]]:
    """Figs. 1-4 of the paper from the runs, as ``(caption, SVG data URI)``.

    Left, the 3D paths of the end effector (black) and the elbow (blue; Fig. 2: red without
    damping) under the paper's method; right, over time for every controller of the
    scenario, the direction error (eq. 17) and the primary task's scale (Fig. 1), the elbow
    speed (Fig. 2) or the elbow's y, x2 (Figs. 3-4).
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    by_run = {key: run for key, run in trajectories.groupby(["scenario", "method"], sort=False)}
    out = []
    for caption, names, column, ylabel in LAYOUT:
        rows = table[table["scenario"].isin(names)]
        if set(rows["scenario"]) != set(names):
            continue
        fig = plt.figure(figsize=(10, 4))
        ax3d = fig.add_subplot(1, 2, 1, projection="3d")
        for name, colour in zip(names[::-1], ("b", "r")):
            paper = rows[(rows["scenario"] == name) & (rows["role"] == "paper")].iloc[0]
            _plot_path(ax3d, by_run[(name, paper["method"])], targets[targets["scenario"] == name], colour,
                       f"elbow, {name}")
        ax3d.legend(fontsize=7)
        top, bottom = fig.add_subplot(2, 2, 2), fig.add_subplot(2, 2, 4)
        group = [(r["scenario"], r["method"], by_run[(r["scenario"], r["method"])]) for _, r in rows.iterrows()]
        _plot_time(top, group, "e_d", "e_d [rad]", len(names) > 1)
        _plot_time(bottom, group, column, ylabel, len(names) > 1)
        bottom.set_xlabel("t [s]")
        out.append((caption, svg_data_uri(fig)))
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
        for caption, src in figures(table, runs, points)
    )
    return [Section("Closed loop: Table I of Sect. VII, ours beside the paper's", table_one_html(table, meta)),
            Section("Closed loop: Figs. 1-4", pictures)]
