"""The HTML report: one self-contained file (jinja2 template, pandas tables, matplotlib
figures embedded as SVG data URIs), built from a run folder alone: ``results.parquet``,
``run.json`` (what ran where: settings, versions, CPU) and, when the run had them, the
closed-loop files under ``closed_loop/`` and the sweep's folder (``sweep/``). It opens with
the verdict, "which method for my loop". A sweep's folder alone gives the verdict and the
sweep's section. The same folder copied to another machine gives the same tables and figures."""

from __future__ import annotations

import shlex
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import jinja2
import numpy as np
import pandas as pd
from markupsafe import Markup

from ..problem_sets.paper_4r import PAPER_4R_ANSWERS
from ..tolerances import AGREE_TOL
from . import summary
from .box_cost import box_cost_sections
from .closed_loop import closed_loop_sections
from .figures import figures, verdict_figure
from .read import read_meta
from .shgeom import TIME_SHIFT
from .sweep import Sweep, is_sweep, read_sweep, sweep_section, verdict_rows
from .tables import Section, html_table, matrix_html, svg_data_uri
from .weighted import weighted_sections

#: What the report says of a results file whose run.json is missing or lacks a field.
UNKNOWN = "unknown"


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


def gap_matrix(gaps: pd.DataFrame) -> str:
    """:func:`~sns_vs_qp.report.summary.scale_gap_summary` as a matrix: a row per method (in its order), per
    level (numbered from 1) its columns ``gap_rate``, ``mean_abs_gap``, ``max_abs_gap``."""
    columns = ["gap_rate", "mean_abs_gap", "max_abs_gap"]
    levels = sorted(gaps["level"].unique())
    wide = gaps.pivot(index="method", columns="level", values=columns).reindex(dict.fromkeys(gaps["method"]))
    wide = wide[[(c, k) for k in levels for c in columns]]
    wide.columns = pd.MultiIndex.from_tuples([(f"level {k + 1}", c) for c, k in wide.columns])
    formats = _rate_formats(gaps)
    table = wide.reset_index()
    return html_table(table, formatters={key: formats[key[1]] for key in table.columns if key[1] in formats})


def opening_command(set_name: str, problem_id, method: str, reference: str) -> str:
    """The command that opens a problem of the run folder with ``method`` and the reference
    (run in the folder; every word quoted for the shell)."""
    words = ["python", "-m", "sns_vs_qp", "solve", f"sets/{set_name}.jsonl", "--index", str(problem_id),
             "--method", str(method).split("[")[0], "--method", reference]
    return " ".join(shlex.quote(w) for w in words)


def honesty_matrix(counts: pd.DataFrame, sets: list[str]) -> str:
    """:func:`~sns_vs_qp.report.summary.honesty_counts` as a matrix: a row per method, a column per set (in the
    order of ``sets``), each cell the honest problems over the problems with the count of each
    clause that failed, highlighted where not every problem is honest."""
    clauses = [c for c in counts.columns if c not in ("method", "set", "problems", "honest")]

    def text(row) -> str:
        failed = ", ".join(f"{c} {row[c]}" for c in clauses if row[c])
        return f"{row['honest']}/{row['problems']}" + (f" ({failed})" if failed else "")

    cells = counts.assign(text=counts.apply(text, axis=1), flag=counts["honest"] < counts["problems"])
    return matrix_html(cells, "method", "set", corner="method \\ set", columns=sets)


def honesty_sections(results: pd.DataFrame, reference: str) -> list[Section]:
    """Honest answers: per method and set, the problems whose every level is honest and those
    with a level that is not, by the clause that failed, then the worst levels with the
    command that opens each."""
    counts = summary.honesty_counts(results)
    text = ("<p>A level is honest when it achieves what its method reports, as the method declares "
            "(docs/honesty.md): the command in the box within the method's accuracy; each level reported "
            "executed at scale s &gt; 0 achieving s xdd (direction-keeping methods); a status optimal only when "
            "every task error is within the accuracy, and the first level no worse than the reference "
            "(least-squares methods). Each cell: the honest problems over the problems of the set, and in "
            "brackets the problems whose first failed clause is each one; highlighted where not every problem "
            "is honest.</p>")
    body = text + honesty_matrix(counts, list(dict.fromkeys(results["set"])))
    cases = summary.dishonest_cases(results)
    if len(cases):
        commands = [opening_command(r["set"], r["problem_id"], r["method"], reference) for _, r in cases.iterrows()]
        body += "<p>The levels furthest beyond their bound; each command, run in the run folder, opens one.</p>"
        body += html_table(cases.assign(command=commands), float_format="{:.3g}".format)
    return [Section("Honest answers", body)]


def errors_section(results: pd.DataFrame, promises: dict) -> list[Section]:
    """Task and direction errors per method and level, each family beside what it aims at."""
    table = summary.errors_by_level(results)
    table.insert(1, "aim", [promises.get(m, {}).get("aim", UNKNOWN) for m in table["method"]])
    text = ("<p>The least-squares hierarchies aim at the smallest task error, the scaling methods at the "
            "largest scale with the direction kept (direction error 0): each is rated by what it aims at, "
            "here and in the figure of task error against direction error.</p>")
    return [Section("Task and direction errors", text + html_table(table, float_format="{:.3g}".format))]


def worst_cases(results: pd.DataFrame, reference: str) -> str:
    """The disagreements, each with the command that opens it from the run folder (quoted for the shell)."""
    worst = summary.disagreements(results)
    if worst.empty:
        return ""
    commands = [opening_command(r["set"], r["problem_id"], r["method"], reference) for _, r in worst.iterrows()]
    return html_table(worst.assign(command=commands), formatters=_rate_formats(worst))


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


def verdict_context(results: pd.DataFrame, parallel: str, sweep: bool) -> dict:
    """What templates/_verdict.html.j2 shows: the picks and every method's row of
    :func:`~sns_vs_qp.report.summary.verdict` over ``results`` (a column ``group`` names the groups)."""
    table = summary.verdict(results)
    return {
        "figure": svg_data_uri(verdict_figure(table)),
        "picks": summary.verdict_picks(table).to_dict("records"),
        "rows": table.to_dict("records"),
        "period_ms": f"{summary.PERIOD * 1e3:g}",
        "rate_hz": f"{1.0 / summary.PERIOD:g}",
        "percentile": summary.VERDICT_PERCENTILE,
        "slack": f"{summary.AGREEMENT_SLACK:g}",
        "sweep": sweep,
        "where": parallel or "one process",
    }


def _environment() -> jinja2.Environment:
    return jinja2.Environment(
        loader=jinja2.PackageLoader("sns_vs_qp.report", "templates"),
        autoescape=jinja2.select_autoescape(["html", "html.j2"]),
    )


def _versions_table(meta: dict) -> Markup:
    versions = meta.get("versions", {})
    return Markup(html_table(pd.DataFrame({"package": list(versions), "version": versions.values()})))


def _sweep_context(sweep: Sweep) -> dict:
    """The sweep's section for the template, its tables marked safe (already escaped)."""
    context = sweep_section(sweep)
    return {k: Markup(v) if isinstance(v, str) and k != "settings_text" else v for k, v in context.items()}


def _side_sections(folder: Path, meta: dict) -> tuple[list[Section], dict | None]:
    """The closed-loop sections and the sweep's section, each read from the run folder: built
    in a second process while the first draws the other figures (drawing them is most of
    the report's time)."""
    closed_loop = closed_loop_sections(folder, meta.get("closed_loop", {}))
    sweep = _sweep_context(read_sweep(folder / meta["sweep_folder"])) if meta.get("sweep_folder") else None
    return closed_loop, sweep


def build_sweep_report(sweep: Sweep, out: Path) -> Path:
    """The report of a sweep folder alone: the verdict over its sizes, then its section."""
    meta = sweep.meta
    html = _environment().get_template("sweep.html.j2").render(
        run_id=sweep.folder.resolve().name,
        date=meta.get("date", UNKNOWN),
        duration_s=meta.get("duration_s", UNKNOWN),
        cpu=meta.get("cpu", UNKNOWN),
        parallel=meta.get("parallel", ""),
        verdict=verdict_context(verdict_rows(sweep), meta.get("parallel", ""), True),
        sweep=_sweep_context(sweep),
        versions_table=_versions_table(meta),
    )
    out.write_text(html)
    return out


def build_report(folder: str | Path, out: str | Path | None = None) -> Path:
    """Write the HTML report of the run folder ``folder`` (or of the folder of a
    ``results.parquet`` given instead) to ``out``, by default ``report.html`` in the folder;
    for a sweep's folder, :func:`build_sweep_report`."""
    folder = Path(folder)
    if folder.suffix == ".parquet":
        results_path, folder = folder, folder.parent
    else:
        results_path = folder / "results.parquet"
    results = pd.read_parquet(results_path)
    meta = read_meta(folder)
    out = Path(out) if out else folder / "report.html"
    if is_sweep(meta):
        return build_sweep_report(Sweep(folder, results, meta), out)
    with ProcessPoolExecutor(max_workers=1) as pool:
        side = pool.submit(_side_sections, folder, meta)
        html = _run_report(folder, results, meta, side)
    out.write_text(html)
    return out


def _run_report(folder: Path, results: pd.DataFrame, meta: dict, side) -> str:
    """The report of a run folder as HTML; ``side`` gives :func:`_side_sections`' result."""
    sweep = read_sweep(folder / meta["sweep_folder"]) if meta.get("sweep_folder") else None
    verdict = results.assign(group=results["set"])
    if sweep is not None:
        verdict = pd.concat([verdict, verdict_rows(sweep)], ignore_index=True)
    reference = meta.get("reference", {}).get("method", "qp-cascade")
    table = summary.method_summary(results)
    ratios = summary.speed_ratios(results)
    sections_speed = [Section("Speed relative to sns-fast", "<p>Each method's solve times over sns-fast's on the "
                              "problems the method ran.</p>" + html_table(ratios, float_format="{:.3g}".format))]
    sections = honesty_sections(results, reference) + errors_section(results, meta.get("promises", {}))
    sections += (sections_speed if len(ratios) else []) + optimal_shortfalls(results) + weighted_sections(results)
    sections += box_cost_sections(results)
    gaps = summary.scale_gap_summary(results)
    per_set = [
        (name, html_table(summary.method_summary(group), formatters=_rate_formats(table)))
        for name, group in results.groupby("set", sort=False)
    ]
    figures_html = figures(results)
    closed_loop, sweep_context = side.result()
    sections += closed_loop
    return _environment().get_template("report.html.j2").render(
        run_id=folder.resolve().name,
        date=meta.get("date", UNKNOWN),
        duration_s=meta.get("duration_s", UNKNOWN),
        cpu=meta.get("cpu", UNKNOWN),
        repeats=meta.get("repeats", int(results["repeats"].max()) if len(results) else 0),
        parallel=meta.get("parallel", ""),
        settings_text=meta.get("settings_text", ""),
        versions_table=_versions_table(meta),
        verdict=verdict_context(verdict, meta.get("parallel", ""), sweep is not None),
        sweep=sweep_context,
        reference=f"{reference} {meta.get('reference', {}).get('options', '')}".strip(),
        agree_tol=AGREE_TOL,
        shift_us=TIME_SHIFT * 1e6,
        repeat_budget_ms=f"{meta.get('repeat_budget_s', float('nan')) * 1e3:g}",
        summary_table=Markup(html_table(table, formatters=_rate_formats(table))),
        per_set=[(n, Markup(t)) for n, t in per_set],
        gap_table=Markup(gap_matrix(gaps)),
        figures=figures_html,
        paper_table=Markup(paper_table(results)),
        sections=[Section(s.title, Markup(s.html)) for s in sections],
        worst=Markup(worst_cases(results, reference)),
    )
