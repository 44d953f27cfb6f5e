"""Table I and Figs. 1-4 of Sect. VII: the closed-loop runs, ours beside the paper's, as
report sections (numbers first, :func:`table_one`; pictures after, :func:`figures`)."""

from __future__ import annotations

import html

import numpy as np
import pandas as pd

from ..methods import methods
from ..report.build import Section, html_table, svg_data_uri
from .scenarios import SCENARIOS, SETTINGS, TABLE_I_COLUMNS, Settings
from .simulation import SimulationResult, run_scenario

#: The scenarios of Table I, in its order.
TABLE_I_SCENARIOS = ("S1", "S2", "S2-damp", "S3", "S4")
#: The QP controller of the table: the cascade on DAQP (the fastest backend on these
#: problems).
QP_CONTROLLER = ("qp-cascade", {"backend": "daqp"})
#: Table I's columns as printed: the paper's name and unit.
TABLE_I_LABELS = {"T_tot": "T_tot [s]", "mean_direction_error": "mean e_d [rad]",
                  "mean_elbow_speed": "mean |xdot_el| [m/s]", "mean_abs_x2": "mean |x2| [m]"}


def paper_controller(name: str) -> tuple[str, dict]:
    """The paper's method for scenario ``name``; ``sns-fast`` (the same answers, compiled)
    stands for ``sns`` when it is registered."""
    method = SCENARIOS[name].method
    if method == "sns" and "sns-fast" in methods():
        method = "sns-fast"
    return method, {}


def controllers(name: str) -> list[tuple[str, dict]]:
    """The controllers Table I runs on scenario ``name``: the paper's, then
    :data:`QP_CONTROLLER` when ``qp-cascade`` is registered."""
    chosen = [paper_controller(name)]
    if QP_CONTROLLER[0] in methods():
        chosen.append(QP_CONTROLLER)
    return chosen


def _load_sns_fast() -> None:
    """Compile ``sns-fast`` (or load it from numba's cache, about 1 s)."""
    from ..methods.sns.fast import compile_kernel

    compile_kernel()


def table_one_runs(settings: Settings = SETTINGS, jobs: int = 2) -> list[SimulationResult]:
    """Every scenario of Table I under each of its :func:`controllers`, on ``jobs`` processes
    (joblib; 1: in this process).

    On processes, the first task compiles ``sns-fast`` and the runs it drives come last: on
    a machine without numba's cache one process compiles it (about 20 s, once) while the
    others run the controllers that do not need it, and every later process (the main
    job's benchmark runs after this) loads it from the cache."""
    runs = [(name, method, options) for name in TABLE_I_SCENARIOS for method, options in controllers(name)]
    if jobs == 1:
        return [run_scenario(name, method, settings=settings, **options) for name, method, options in runs]
    from joblib import Parallel, delayed

    order = sorted(range(len(runs)), key=lambda i: runs[i][1] == "sns-fast")
    tasks = [delayed(run_scenario)(runs[i][0], runs[i][1], settings=settings, **runs[i][2]) for i in order]
    if any(method == "sns-fast" for _, method, _ in runs):
        tasks.insert(0, delayed(_load_sns_fast)())
    done = Parallel(n_jobs=jobs)(tasks)[len(tasks) - len(runs):]
    results = [None] * len(runs)
    for i, result in zip(order, done):
        results[i] = result
    return results


def table_one(results: list[SimulationResult]) -> pd.DataFrame:
    """Table I side by side: per run, each column of the paper (``... (paper)``) beside ours,
    then whether the run finished, its largest limit violation, the samples the hardware
    clipped and the method failed, the median solve time and the real-time factor."""
    rows = []
    for result in results:
        summary, paper = result.summary, result.scenario.paper
        row = {"scenario": result.scenario.name, "method": result.method}
        for k, key in enumerate(TABLE_I_COLUMNS):
            row[TABLE_I_LABELS[key]] = summary[key]
            row[f"{TABLE_I_LABELS[key]} (paper)"] = paper[k] if paper else np.nan
        row.update({
            "finished": summary["finished"],
            "max violation": summary["max_bound_violation"],
            "clipped": summary["clipped_steps"],
            "failed": summary["failed_steps"],
            "solve median [us]": summary["solve_time_median_us"],
            "real-time factor": summary["real_time_factor"],
        })
        rows.append(row)
    return pd.DataFrame(rows)


def _by_scenario(results: list[SimulationResult]) -> dict[str, list[SimulationResult]]:
    grouped: dict[str, list[SimulationResult]] = {}
    for result in results:
        grouped.setdefault(result.scenario.name, []).append(result)
    return grouped


#: Samples per plotted point (the SVGs stay small).
PLOT_STRIDE = 5


def _plot_path(ax, result: SimulationResult, elbow_colour: str, label: str = "") -> None:
    tr = result.trajectory.iloc[::PLOT_STRIDE]
    ax.plot(tr["ee_x"], tr["ee_y"], tr["ee_z"], color="k", lw=0.8)
    ax.plot(tr["elbow_x"], tr["elbow_y"], tr["elbow_z"], color=elbow_colour, lw=0.8, label=label)
    closed = np.vstack([result.targets, result.targets[:1]])
    ax.plot(closed[:, 0], closed[:, 1], closed[:, 2], "o", color="grey", ms=3)
    ax.set_xlabel("X [m]")
    ax.set_ylabel("Y [m]")
    ax.set_zlabel("Z [m]")


def _plot_time(ax, results: list[SimulationResult], column: str, ylabel: str, named: bool) -> None:
    for result, style in zip(results, ("-", "--", "-.", ":")):
        tr = result.trajectory.iloc[::PLOT_STRIDE]
        label = f"{result.scenario.name} {result.method}" if named else result.method
        ax.plot(tr["t"], tr[column], style, lw=0.8, label=label)
    ax.set_ylabel(ylabel)
    ax.legend(fontsize=7)


def figures(results: list[SimulationResult]) -> list[tuple[str, str]]:
    """Figs. 1-4 of the paper from our runs, as ``(caption, SVG data URI)``.

    Left, the 3D paths of the end effector (black) and the elbow (blue; Fig. 2: red without
    damping) under the paper's method; right, over time for every controller of the
    scenario, the direction error (eq. 17) and the primary task's scale (Fig. 1), the elbow
    speed (Fig. 2) or the elbow's y, x2 (Figs. 3-4).
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    runs = _by_scenario(results)
    layout = (
        ("Fig. 1: S1, pseudoinverse + standard task scaling", ("S1",), "scale_1", "scale s_1"),
        ("Fig. 2: S2, SNS without (red) and with (blue) self-motion damping", ("S2", "S2-damp"), "elbow_speed",
         "|xdot_el| [m/s]"),
        ("Fig. 3: S3, two tasks, task priority + standard task scaling", ("S3",), "elbow_y", "x2 [m]"),
        ("Fig. 4: S4, two tasks, SNS", ("S4",), "elbow_y", "x2 [m]"),
    )
    out = []
    for caption, names, column, ylabel in layout:
        if not all(name in runs for name in names):
            continue
        fig = plt.figure(figsize=(10, 4))
        ax3d = fig.add_subplot(1, 2, 1, projection="3d")
        for name, colour in zip(names[::-1], ("b", "r")):
            _plot_path(ax3d, runs[name][0], colour, f"elbow, {name}")
        ax3d.legend(fontsize=7)
        top, bottom = fig.add_subplot(2, 2, 2), fig.add_subplot(2, 2, 4)
        group = [result for name in names for result in runs[name]]
        _plot_time(top, group, "e_d", "e_d [rad]", len(names) > 1)
        _plot_time(bottom, group, column, ylabel, len(names) > 1)
        bottom.set_xlabel("t [s]")
        out.append((caption, svg_data_uri(fig)))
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


def _choices(settings: Settings) -> str:
    return (
        f"<p>T = {settings.T * 1e3:g} ms, k_P = {settings.k_P:g}, k_D = {settings.k_D:g}, k_d = {settings.k_d:g}, "
        f"k_e = {settings.k_e:g} (the paper's). Open choices (<code>sns_vs_qp.scenarios.Settings</code>, "
        f"the README, <em>Closed-loop runs</em>): vertices from the top one, clockwise seen from +X; vertex "
        f"tolerance epsilon = {settings.epsilon * 100:g} cm (the lower-left vertex is 2.3 cm out of the "
        f"model's reach); the first leg from q(0) is driven by the same law and counted in T_tot; the "
        f"velocity of the current sample in eqs. (15)-(16); a run ends at its last point or at "
        f"{settings.max_time:g} s (then not finished, T_tot empty). The hardware clips every command "
        f"to the box of eq. (7); <em>max violation</em> is the largest excess of the joint range [rad], "
        f"velocity [rad/s] or acceleration [rad/s^2] limits the method's own commands ask for. "
        f"Real-time factor: simulated time over the wall time of the whole loop (model, box, "
        f"problem, solve).</p>"
    )


def table_one_section(settings: Settings = SETTINGS, jobs: int = 2) -> list[Section]:
    """The report's closed-loop sections: Table I side by side (and the settings), then
    Figs. 1-4, from :func:`table_one_runs` (``jobs`` processes)."""
    results = table_one_runs(settings, jobs)
    table = table_one(results)
    missing = "" if QP_CONTROLLER[0] in methods() else (
        f"<p class='warning'>{QP_CONTROLLER[0]} is not registered: the table has the paper's methods only.</p>"
    )
    body = missing + _choices(settings) + html_table(table, formatters=_formats(table))
    pictures = "".join(
        f"<figure><img src='{src}' alt='{html.escape(caption)}'><figcaption>{html.escape(caption)}</figcaption>"
        f"</figure>"
        for caption, src in figures(results)
    )
    return [Section("Closed loop: Table I of Sect. VII, ours beside the paper's", body),
            Section("Closed loop: Figs. 1-4", pictures)]
