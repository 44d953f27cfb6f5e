"""The main job end to end: ``run --quick`` on a small selection, the Parquet it writes,
and a report that parses, with one summary row per method and figures that load."""

import shutil
import subprocess
from html.parser import HTMLParser

import pandas as pd
import pytest

from sns_vs_qp.benchmark.runner import COLUMNS
from sns_vs_qp.cli import main
from sns_vs_qp.tolerances import AGREE_TOL

#: Thousands of problems, or a whole run: the slow part of the suite.
pytestmark = pytest.mark.slow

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


def test_run_writes_parquet_with_documented_columns(quick_run):
    frame = pd.read_parquet(quick_run / "results.parquet")
    assert list(frame.columns) == list(COLUMNS)
    assert set(frame["set"]) == {"paper-4r", "random", "lwr", "hard"}
    assert (quick_run / "run.json").exists() and (quick_run / "sets" / "lwr.jsonl").exists()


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


def test_report_rebuilds_from_results(quick_run, capsys):
    (quick_run / "report.html").unlink()
    assert main(["report", str(quick_run / "results.parquet")]) == 0
    assert (quick_run / "report.html").exists()
    assert "report.html" in capsys.readouterr().out


def test_a_copy_of_the_run_folder_gives_the_same_report(quick_run, tmp_path):
    copy = tmp_path / "elsewhere" / quick_run.name
    shutil.copytree(quick_run, copy)
    (copy / "report.html").unlink()
    assert main(["report", str(copy)]) == 0
    assert (copy / "report.html").read_bytes() == (quick_run / "report.html").read_bytes()


@pytest.mark.skipif(shutil.which("chromium") is None, reason="chromium is not installed")
def test_every_figure_loads_in_chromium(quick_run, tmp_path):
    dom = subprocess.run(
        ["chromium", "--headless", "--no-sandbox", "--disable-gpu", "--disable-background-networking",
         "--disable-component-update", "--disable-sync", "--no-first-run", f"--user-data-dir={tmp_path}",
         "--virtual-time-budget=10000", "--dump-dom", (quick_run / "report.html").as_uri()],
        capture_output=True, text=True, timeout=120, check=True,
    ).stdout
    parser = Tables()
    parser.feed(dom)
    total = dom.split('data-total="')[1].split('"')[0]
    loaded = dom.split('data-loaded="')[1].split('"')[0]
    assert int(total) == len(parser.images) >= 4
    assert loaded == total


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
