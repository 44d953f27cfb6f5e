"""The measures of the house the docs and the code keep (docs/tests.md, *The house*).

Checks, and prints each measure with its limit:

- the hand-written docs (``docs/**/*.md`` but ``docs/results/`` and ``docs/api/``) at most
  60 KB in all, the README under 15 KB;
- every module docstring of the package at most 15 lines;
- no function longer than 100 lines in ``methods/sns/kernel.py``, 80 elsewhere (its
  docstring not counted);
- no moved module name in the package's strings and comments, and no problem id
  (``hard-297``) or measured time (``110 s``, ``0.48 us``) in its docstrings and comments: a
  time on a line that calls it a setting, a limit or the paper's is not one.

``python scripts/check_house.py`` exits 1 and names every place that breaks one.
"""

from __future__ import annotations

import ast
import re
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
PACKAGE = ROOT / "sns_vs_qp"

DOCS_LIMIT = 60 * 1024  # 60 KB
README_LIMIT = 15 * 1024  # 15 KB
MODULE_DOCSTRING_LINES = 15
FUNCTION_LINES = 80
KERNEL_FUNCTION_LINES = 100
KERNEL = PACKAGE / "methods" / "sns" / "kernel.py"

#: A problem's id as the sets name them: ``<set>-<seed>-<index>``.
PROBLEM_ID = re.compile(r"\b(?:random|lwr-torque|lwr|hard|sweep|robot|humanoid)-\d+-\d+\b")
#: A measured time: a number followed by a unit of seconds.
TIMING = re.compile(r"(?<![\w.])\d+(?:\.\d+)?(?:e-?\d+)?\s?(?:s|ms|us|µs|ns|min)\b(?![-\w])")
#: A time on a line that names it a setting, a limit or the paper's is not a measurement.
SETTING = re.compile(r"limit|period|paper|Table I|Sect\.|max_time|horizon|budget|setting", re.IGNORECASE)
#: Modules that moved (CHANGELOG.md): their old names must not be written anywhere.
MOVED_MODULES = re.compile(
    r"\bsns_vs_qp\.(?:scenarios|simulation|summary|shgeom|bench|run|qp_backends|qp_cascade|qp_lexls|daqp_hier|sns_fast"
    r"|sns_optimal)\b|\bqp_backends\b|\bChunkStore\b|\bqp[./]hierarchy\b|\bqp/backends\.py\b")


def docstring_node(node: ast.AST) -> ast.Expr | None:
    """The docstring statement of a module, class or function, or None."""
    first = getattr(node, "body", [None])[0] if getattr(node, "body", None) else None
    if isinstance(first, ast.Expr) and isinstance(first.value, ast.Constant) and isinstance(first.value.value, str):
        return first
    return None


def docstrings(tree: ast.AST) -> list[tuple[int, str]]:
    """The docstrings of a module, its classes and functions, with their first line numbers."""
    return [(doc.lineno, doc.value.value) for node in ast.walk(tree)
            if isinstance(node, ast.Module | ast.ClassDef | ast.FunctionDef | ast.AsyncFunctionDef)
            and (doc := docstring_node(node)) is not None]


def lines_of(chunks: list[tuple[int, str]]) -> list[tuple[int, str]]:
    """Each line of each ``(first line, text)`` chunk with its own line number."""
    return [(first + i, line) for first, text in chunks for i, line in enumerate(text.splitlines())]


def code_text(path: Path) -> tuple[list[tuple[int, str]], list[tuple[int, str]]]:
    """The prose of a module (docstrings and comments) and every string literal, line by line."""
    source = path.read_text()
    tree = ast.parse(source)
    comments = [(i, line.split("#", 1)[1]) for i, line in enumerate(source.splitlines(), 1) if "#" in line]
    strings = [(node.lineno, node.value) for node in ast.walk(tree)
               if isinstance(node, ast.Constant) and isinstance(node.value, str)]
    prose = sorted(set(lines_of(docstrings(tree)) + comments))
    return prose, sorted(set(lines_of(strings) + comments))


def function_lengths(path: Path):
    """``(name, first line, lines)`` of every function of a module, its docstring not counted."""
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.FunctionDef | ast.AsyncFunctionDef):
            doc = docstring_node(node)
            yield node.name, node.lineno, (node.end_lineno - node.lineno + 1
                                           - (0 if doc is None else doc.end_lineno - doc.lineno + 1))


def hand_written_docs() -> list[Path]:
    docs = ROOT / "docs"
    return sorted(p for p in docs.rglob("*.md") if p.relative_to(docs).parts[0] not in ("results", "api", "_build"))


def main() -> int:
    problems: list[str] = []
    docs_size = sum(p.stat().st_size for p in hand_written_docs())
    readme_size = (ROOT / "README.md").stat().st_size
    print(f"hand-written docs: {docs_size} bytes (limit {DOCS_LIMIT}); README: {readme_size} (limit {README_LIMIT})")
    if docs_size > DOCS_LIMIT:
        problems.append(f"docs: {docs_size} bytes of hand-written Markdown, limit {DOCS_LIMIT}")
    if readme_size >= README_LIMIT:
        problems.append(f"README.md: {readme_size} bytes, limit {README_LIMIT}")
    longest_doc = 0
    longest = {KERNEL_FUNCTION_LINES: 0, FUNCTION_LINES: 0}
    for path in sorted(PACKAGE.rglob("*.py")):
        where = path.relative_to(ROOT)
        doc = ast.get_docstring(ast.parse(path.read_text()), clean=False) or ""
        doc_lines = len(doc.strip().splitlines())
        longest_doc = max(longest_doc, doc_lines)
        if doc_lines > MODULE_DOCSTRING_LINES:
            problems.append(f"{where}: module docstring of {doc_lines} lines, limit {MODULE_DOCSTRING_LINES}")
        limit = KERNEL_FUNCTION_LINES if path == KERNEL else FUNCTION_LINES
        for name, line, length in function_lengths(path):
            longest[limit] = max(longest[limit], length)
            if length > limit:
                problems.append(f"{where}:{line}: {name} has {length} lines, limit {limit}")
        prose, text = code_text(path)
        for line, words in prose:
            problems += [f"{where}:{line}: a problem id: {m.group(0)!r}" for m in PROBLEM_ID.finditer(words)]
            if not SETTING.search(words):
                problems += [f"{where}:{line}: a timing: {m.group(0)!r}" for m in TIMING.finditer(words)]
        for line, words in text:
            problems += [f"{where}:{line}: a moved name: {m.group(0)!r}" for m in MOVED_MODULES.finditer(words)]
    print(f"longest module docstring: {longest_doc} lines (limit {MODULE_DOCSTRING_LINES}); longest function: "
          f"{longest[KERNEL_FUNCTION_LINES]} lines in the kernel (limit {KERNEL_FUNCTION_LINES}), "
          f"{longest[FUNCTION_LINES]} elsewhere (limit {FUNCTION_LINES})")
    for problem in problems:
        print(problem)
    print(f"{len(problems)} places break the house's measures" if problems else "the house's measures hold")
    return 1 if problems else 0


if __name__ == "__main__":
    sys.exit(main())
