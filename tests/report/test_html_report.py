"""The main job end to end: ``run --quick`` on a small selection, the Parquet it writes,
and a report that parses, with one summary row per method and figures that load; the
report and a sweep's as a reader sees them in Chromium (no table wider than the page, every
figure at least 600 px wide); the matrices and the one style per family of methods."""

import html
import json
import shutil
import subprocess
from html.parser import HTMLParser

import pandas as pd
import pytest

from sns_vs_qp.benchmark.runner import COLUMNS
from sns_vs_qp.benchmark.settings import ExecutionSettings
from sns_vs_qp.benchmark.sweep import random_point, run_sweep
from sns_vs_qp.cli import main
from sns_vs_qp.report.build import honesty_matrix
from sns_vs_qp.report.style import FAMILIES, OTHER, family, method_style, ordered
from sns_vs_qp.report.sweep import exponent_matrix
from sns_vs_qp.tolerances import AGREE_TOL

METHODS = ["sns", "sns-optimal", "tp-clip", "tp-scaled", "qp-cascade"]


class Tables(HTMLParser):
    """Collects the rows of the table inside ``<div id="summary">`` and the figures."""

    def __init__(self):
        super().__init__()
        self.in_summary = False
        self.rows = []
        self.images = []

    def handle_starttag(self, tag, attrs):
        attrs = dict(attrs)
        if tag == "div" and attrs.get("id") == "summary":
            self.in_summary = True
        elif tag == "tr" and self.in_summary:
            self.rows.append([])
        elif tag == "img":
            self.images.append(attrs.get("src", ""))

    def handle_endtag(self, tag):
        if tag == "div":
            self.in_summary = False

    def handle_data(self, data):
        if self.in_summary and self.rows and data.strip():
            self.rows[-1].append(data.strip())


@pytest.fixture(scope="module")
def quick_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("run")
    # the sweep's section: tests/experiments/test_sweep.py
    args = ["run", "--quick", "--count", "8", "--out", str(out), "--no-progress", "--no-sweep"]
    for m in METHODS:
        args += ["--methods", m]
    assert main(args) == 0
    return out


@pytest.mark.slow
def test_run_writes_parquet_with_documented_columns(quick_run):
    frame = pd.read_parquet(quick_run / "results.parquet")
    assert list(frame.columns) == list(COLUMNS)
    assert set(frame["set"]) == {"paper-4r", "random", "lwr", "hard", "lwr-torque"}
    assert (quick_run / "run.json").exists() and (quick_run / "sets" / "lwr.jsonl").exists()


@pytest.mark.slow
def test_report_parses_with_one_summary_row_per_method(quick_run):
    frame = pd.read_parquet(quick_run / "results.parquet")
    parser = Tables()
    parser.feed((quick_run / "report.html").read_text())
    header, *rows = parser.rows
    assert header[0] == "method"
    assert sorted(r[0] for r in rows) == sorted(frame["method"].unique())
    assert len(parser.images) >= 4 and all(src.startswith("data:image/svg+xml;base64,") for src in parser.images)
    optimal = frame[(frame["method"] == "sns-optimal") & (frame["level"] == 0)]
    short = int((optimal["lex_gap"] < -AGREE_TOL).sum())
    assert f"{short} of {len(optimal)} problems end below the reference" in (quick_run / "report.html").read_text()


@pytest.mark.slow
def test_report_rebuilds_from_results(quick_run, capsys):
    (quick_run / "report.html").unlink()
    assert main(["report", str(quick_run / "results.parquet")]) == 0
    assert (quick_run / "report.html").exists()
    assert "report.html" in capsys.readouterr().out


@pytest.mark.slow
def test_a_copy_of_the_run_folder_gives_the_same_report(quick_run, tmp_path):
    copy = tmp_path / "elsewhere" / quick_run.name
    shutil.copytree(quick_run, copy)
    (copy / "report.html").unlink()
    assert main(["report", str(copy)]) == 0
    assert (copy / "report.html").read_bytes() == (quick_run / "report.html").read_bytes()


def dump_dom(page, tmp_path, *options) -> str:
    """The DOM of ``page`` once headless Chromium has loaded it (and run its scripts)."""
    return subprocess.run(
        ["chromium", "--headless", "--no-sandbox", "--disable-gpu", "--disable-background-networking",
         "--disable-component-update", "--disable-sync", "--no-first-run", f"--user-data-dir={tmp_path / 'chromium'}",
         "--virtual-time-budget=10000", *options, "--dump-dom", page.as_uri()],
        capture_output=True, text=True, timeout=120, check=True,
    ).stdout


needs_chromium = pytest.mark.skipif(shutil.which("chromium") is None, reason="chromium is not installed")


@pytest.mark.slow
@needs_chromium
def test_every_figure_loads_in_chromium(quick_run, tmp_path):
    dom = dump_dom(quick_run / "report.html", tmp_path)
    parser = Tables()
    parser.feed(dom)
    total = dom.split('data-total="')[1].split('"')[0]
    loaded = dom.split('data-loaded="')[1].split('"')[0]
    assert int(total) == len(parser.images) >= 4
    assert loaded == total


#: The width [px] of the window the report is read in, and the least width a figure is shown at.
WINDOW_WIDTH = 1400
FIGURE_WIDTH = 600
#: Once the page has loaded, with every <details> open: the width of the page's content box
#: and of all it holds, the right edge of each table and of the box that scrolls it (the
#: table itself when none does), whether it is the summary per method, and the width of each
#: figure as shown, written into the page as JSON.
MEASURE = """<script>
window.addEventListener("load", function () {
  document.querySelectorAll("details").forEach(function (d) { d.open = true; });
  var root = document.documentElement;
  var out = {page: root.clientWidth, content: root.scrollWidth, tables: [], figures: []};
  document.querySelectorAll("table").forEach(function (t) {
    var box = t.closest(".table-scroll") || t;
    out.tables.push({right: t.getBoundingClientRect().right, box: box.getBoundingClientRect().right,
                     summary: t.closest("#summary") !== null,
                     head: t.rows.length ? t.rows[0].textContent.trim().slice(0, 40) : ""});
  });
  document.querySelectorAll("figure img").forEach(function (i) {
    out.figures.push({title: i.alt, width: i.getBoundingClientRect().width});
  });
  var pre = document.createElement("pre");
  pre.id = "layout";
  pre.textContent = JSON.stringify(out);
  document.body.appendChild(pre);
});
</script>"""


def layout(report, tmp_path) -> dict:
    """:data:`MEASURE` of ``report`` in headless Chromium, its window :data:`WINDOW_WIDTH` wide."""
    page = tmp_path / "measured.html"
    page.write_text(report.read_text().replace("</body>", MEASURE + "</body>"))
    dom = dump_dom(page, tmp_path, f"--window-size={WINDOW_WIDTH},1000")
    return json.loads(html.unescape(dom.split('<pre id="layout">')[1].split("</pre>")[0]))


@pytest.fixture(scope="module")
def sweep_folder(tmp_path_factory):
    """A sweep of two sizes and five methods (ten labels), reported from its folder alone."""
    folder = tmp_path_factory.mktemp("sweep") / "sweep"
    methods = ("tp-clip", "tp-scaled", "daqp-hier", "qp-lexls", "qp-cascade")
    run_sweep(ExecutionSettings(out=folder, methods=methods, repeats=1, jobs=2, progress=False),
              [random_point(7, 3), random_point(14, 3)])
    assert main(["report", str(folder)]) == 0
    return folder


@pytest.mark.slow
@needs_chromium
@pytest.mark.parametrize("folder", ["quick_run", "sweep_folder"])
def test_no_table_is_wider_than_the_page_and_every_figure_is_600_px_wide(folder, request, tmp_path):
    measured = layout(request.getfixturevalue(folder) / "report.html", tmp_path)
    page = measured["page"]
    assert WINDOW_WIDTH - 20 <= page <= WINDOW_WIDTH  # the window less its scroll bar
    assert measured["content"] <= page  # nothing makes the page scroll sideways
    wide = [(t["head"], t["box"]) for t in measured["tables"] if t["box"] > page]
    assert measured["tables"] and wide == []
    if folder == "quick_run":  # the summary per method fits as it is, not scrolled
        summary = [t for t in measured["tables"] if t["summary"]]
        assert len(summary) == 1 and summary[0]["right"] <= summary[0]["box"]
    narrow = [(f["title"], f["width"]) for f in measured["figures"] if f["width"] < FIGURE_WIDTH]
    assert len(measured["figures"]) >= 3 and narrow == []


def test_the_honest_answers_are_one_matrix_of_methods_by_sets_flagged_where_not_all_are_honest():
    counts = pd.DataFrame({"method": ["sns", "sns", "qp-lexls", "qp-lexls"], "set": ["lwr", "hard", "lwr", "hard"],
                           "problems": [60, 60, 60, 60], "honest": [60, 57, 60, 60], "box": [0, 2, 0, 0],
                           "first level": [0, 1, 0, 0]})
    table = honesty_matrix(counts, ["hard", "lwr"])
    rows = [row.split("</tr>")[0] for row in table.split("<tr>")[1:]]
    assert rows[0] == "<th>method \\ set</th><th>hard</th><th>lwr</th>"
    assert rows[1] == '<td>sns</td><td class="flag">57/60 (box 2, first level 1)</td><td>60/60</td>'
    assert rows[2] == "<td>qp-lexls</td><td>60/60</td><td>60/60</td>"
    assert len(rows) == 3


def test_the_fitted_exponents_are_one_matrix_of_methods_by_sources():
    fits = pd.DataFrame({"source": ["random stacks", "random stacks", "chain"], "method": ["sns", "daqp-hier", "sns"],
                         "exponent": [1.234, 0.5, float("nan")], "n_fitted": ["7, 14", "7", "14"],
                         "cut": ["", "14", ""]})
    curves = pd.DataFrame({"source": ["random stacks", "random stacks", "chain"], "axis": ["n", "n", "n"],
                           "n": [7.0, 14.0, 14.0]})
    table = exponent_matrix(fits, curves)
    rows = [row.split("</tr>")[0] for row in table.split("<tr>")[1:]]
    assert rows[0] == "<th>method \\ source</th><th>random stacks (n = 7, 14)</th><th>chain (n = 14)</th>"
    assert rows[1] == "<td>sns</td><td>1.23</td><td>-</td>"
    assert rows[2] == '<td>daqp-hier</td><td class="flag">0.50 (fitted n = 7; cut n = 14)</td><td>-</td>'


def test_each_family_of_methods_has_one_colour_map_and_one_marker_used_for_its_every_member():
    assert len({f.marker for f in (*FAMILIES, OTHER)}) == len(FAMILIES) + 1
    assert len({f.colours for f in (*FAMILIES, OTHER)}) == len(FAMILIES) + 1
    backends = [method_style(f"qp-cascade[{b}]") for b in ("proxqp", "osqp", "clarabel", "daqp", "quadprog", "piqp")]
    assert {s["marker"] for s in backends} == {"s"} and len({s["color"] for s in backends}) == 6
    assert family("qp-cascade[daqp]").name == "qp-cascade" and family("tp-clip").name == "task priority"
    assert family("plugin-method") is OTHER and method_style("plugin-method") == method_style("plugin-method")
    assert method_style("sns")["marker"] != method_style("daqp-hier")["marker"]
    assert ordered(["daqp-hier", "tp-clip", "qp-cascade[osqp]", "sns-fast", "qp-lexls", "sns", "other"]) == [
        "sns", "sns-fast", "tp-clip", "qp-cascade[osqp]", "qp-lexls", "daqp-hier", "other"]


HOSTILE_SET = "<script>alert(1)</script>$(touch pwned); rm -rf ~ '"
HOSTILE_PROBLEM = "<img src=x onerror=alert(1)>lwr-7"


class Page(HTMLParser):
    """The elements and the text of a page, as a browser would read them."""

    def __init__(self):
        super().__init__()
        self.tags, self.text = [], []

    def handle_starttag(self, tag, attrs):
        self.tags.append((tag, dict(attrs)))

    def handle_data(self, data):
        self.text.append(data)


@pytest.mark.slow
def test_names_in_the_results_are_text_and_printed_commands_quote_them(quick_run, tmp_path):
    """A results file is data: a set or problem name holding HTML is shown as text, never as
    elements, and the commands the report prints pass it to the shell as one word."""
    import shlex

    copy = tmp_path / "hostile"
    shutil.copytree(quick_run, copy)
    frame = pd.read_parquet(copy / "results.parquet")
    sets = set(frame["set"])
    frame["set"] = frame["set"] + HOSTILE_SET
    frame["problem"] = HOSTILE_PROBLEM
    frame.to_parquet(copy / "results.parquet", index=False)
    (copy / "report.html").unlink()
    assert main(["report", str(copy)]) == 0
    hostile, clean = Page(), Page()
    hostile.feed((copy / "report.html").read_text())
    clean.feed((quick_run / "report.html").read_text())
    assert [t for t, _ in hostile.tags].count("script") == [t for t, _ in clean.tags].count("script")
    assert not any(name.startswith("on") for _, attrs in hostile.tags for name in attrs)
    text = "".join(hostile.text)
    assert HOSTILE_SET in text
    commands = [line.strip() for chunk in hostile.text for line in chunk.splitlines()
                if line.strip().startswith("python -m sns_vs_qp solve")]
    assert commands, "the report prints no command that opens a problem"
    for command in commands:
        assert shlex.split(command)[4] in {f"sets/{name}{HOSTILE_SET}.jsonl" for name in sets}
