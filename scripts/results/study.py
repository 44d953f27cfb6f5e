"""docs/results/table_one_study.md and its csv, png and jsonl: the study of Table I's settings
and the calibrated preset (scripts/table_one_study.py's function), every run measured anew."""

from __future__ import annotations

from table_one_study import GRID, study

from .common import Context

NAME, TITLE = "table_one_study", "Table I study: results"
#: The grid of ``--quick``: one tolerance and one strength at the reachable placement.
QUICK_GRID = (("shifted", 0.03, (16.0,)),)


def make(ctx: Context) -> None:
    store = ctx.out / "table_one_study.jsonl"
    store.unlink(missing_ok=True)  # every run measured again
    preset = study(ctx.out, ctx.jobs, grid=QUICK_GRID if ctx.quick else GRID, command=ctx.command)
    body = (ctx.out / f"{NAME}.md").read_text().split("\n", 1)[1].lstrip()
    ctx.write(NAME, TITLE, [body], note=(
        f"Besides this page, `table_one_study.csv`, `table_one_study.png` and `table_one_study.jsonl` (every run). "
        f"The preset found: epsilon {preset['epsilon']:g} m, A_max x {preset['a_max_factor']:.3g}."))
