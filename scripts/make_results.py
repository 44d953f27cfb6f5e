"""Regenerate the pages of docs/results/ and the pictures of the docs from the current code.

    python scripts/make_results.py [PAGE ...] [--quick] [--out DIR] [--jobs 2]

Each PAGE (none: all of them, in this order) is a module of ``scripts/results/`` whose
``make`` runs what the page measures and writes it, headed by this command, the date, the
package's version and commit, and the ``pinv`` yardstick of the same process:

- ``agreement``, ``qp-sets``, ``speed``, ``default-run``, ``sweep`` (and its figure
  ``sweep-time-against-n.svg``), ``table_one_study`` (and its csv, png, jsonl),
  ``closed-loop`` (which reads the study's files), ``torque-box``: ``docs/results/<PAGE>.md``;
- ``report.png``: ``docs/report.png``, a quick run's report shot by headless Chromium.

``--quick`` runs every page on small counts, a check that the script works, and writes the
pages and pictures to ``--out`` (default ``reports/results-quick``), never to docs/.
Full-size, the pages take from seconds (torque-box) to tens of minutes (table_one_study):
docs/results/index.md lists them. Run from the checkout, e.g. ``PYTHONPATH=$PWD python
scripts/make_results.py torque-box agreement``.
"""

from __future__ import annotations

import argparse
import shlex
import sys
import tempfile
import time
from pathlib import Path

from results import agreement, closed_loop, default_run, qp_sets, report_png, speed, study, sweep, torque_box
from results.common import ROOT, Context

#: The pages, by the name the command line gives, in the order made.
#: table_one_study before closed-loop, which reads the study's files.
PAGES = {module.NAME: module for module in (agreement, qp_sets, speed, default_run, sweep, study, closed_loop,
                                            torque_box, report_png)}


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("pages", nargs="*", metavar="PAGE", help=f"one of {', '.join(PAGES)} (default: all)")
    parser.add_argument("--quick", action="store_true", help="small counts, into --out (a check of the script)")
    parser.add_argument("--out", type=Path, help="folder of the pages (default docs/results; --quick: "
                                                 "reports/results-quick)")
    parser.add_argument("--jobs", type=int, default=2, help="processes of the pages that run several (default 2)")
    args = parser.parse_args(argv)
    unknown = [page for page in args.pages if page not in PAGES]
    if unknown:
        parser.error(f"unknown page {', '.join(unknown)}; the pages: {', '.join(PAGES)}")
    out = args.out or ROOT / ("reports/results-quick" if args.quick else "docs/results")
    out.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory(prefix="make-results-") as scratch:
        for name in args.pages or list(PAGES):
            ctx = Context(quick=args.quick, out=out, pictures=out if args.quick or args.out else ROOT / "docs",
                          scratch=Path(scratch), jobs=args.jobs, command=shlex.join(
                              ["python", "scripts/make_results.py", name, *(["--quick"] if args.quick else [])]))
            print(f"== {name}", flush=True)
            ctx.begin()
            PAGES[name].make(ctx)
            print(f"== {name}: {time.perf_counter() - ctx.started:.0f} s", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
