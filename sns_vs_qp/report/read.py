"""What the report reads of a run folder, checked: ``results.parquet`` and ``run.json``.

Every error is a :class:`~sns_vs_qp.errors.RunFolderError` naming the file and what is wrong
with it (missing, a folder, not Parquet, a column missing or of the wrong kind, no rows;
``run.json`` not JSON or not an object), so that ``python -m sns_vs_qp report`` says it in
one line instead of failing halfway through the page.
"""

from __future__ import annotations

from pathlib import Path

import pandas as pd

from ..errors import RunFolderError
from ..jsonfile import read_json

#: The columns of the results the report reads, and the kind of each: ``text``, ``integer``,
#: ``number`` (integer or float), ``bool`` or ``list`` (the command, one array per row).
REPORT_COLUMNS = {
    "set": "text", "problem_id": "integer", "problem": "text", "method": "text", "status": "text",
    "level": "integer", "scale": "number", "reference_scale": "number", "scale_gap": "number",
    "lex_gap": "number", "lex_level": "integer", "priority_kept": "bool", "agree": "bool",
    "box_violation": "number", "solve_time": "number", "iterations": "number", "repeats": "integer",
    "qdd": "list",
}

_KIND_TESTS = {
    "text": pd.api.types.is_string_dtype,
    "integer": pd.api.types.is_integer_dtype,
    "number": lambda dtype: pd.api.types.is_numeric_dtype(dtype) and not pd.api.types.is_bool_dtype(dtype),
    "bool": pd.api.types.is_bool_dtype,
    "list": pd.api.types.is_object_dtype,
}


def run_paths(path: str | Path) -> tuple[Path, Path]:
    """``(results file, run folder)`` of ``path``: a run folder, or its ``results.parquet``."""
    path = Path(path)
    if path.suffix == ".parquet":
        return path, path.parent
    return path / "results.parquet", path


def read_results(path: Path) -> pd.DataFrame:
    """The results table at ``path``, with every column of :data:`REPORT_COLUMNS` of its kind
    and at least one row; RunFolderError naming the file otherwise."""
    if path.is_dir():
        raise RunFolderError(f"{path}: is a folder, not a results file")
    if not path.exists():
        raise RunFolderError(f"{path}: no such file (a run folder holds results.parquet once its run has finished)")
    try:
        results = pd.read_parquet(path)
    except Exception as exc:  # pyarrow's errors for a file that is not Parquet, or truncated
        reason = str(exc).strip().splitlines()[0] if str(exc).strip() else type(exc).__name__
        raise RunFolderError(f"{path}: not a readable Parquet file ({reason})") from None
    missing = [c for c in REPORT_COLUMNS if c not in results.columns]
    if missing:
        raise RunFolderError(f"{path}: not a results file of this package: it lacks the column(s) "
                             f"{', '.join(missing)}")
    for column, kind in REPORT_COLUMNS.items():
        if not _KIND_TESTS[kind](results[column].dtype):
            raise RunFolderError(f"{path}: column {column!r} holds {results[column].dtype}, expected {kind} values")
    if results.empty:
        raise RunFolderError(f"{path}: holds no rows")
    return results


def read_meta(folder: Path) -> dict:
    """``run.json`` of the run folder (an empty dict when there is none); RunFolderError when
    it is not a JSON object."""
    path = folder / "run.json"
    if not path.exists():
        return {}
    meta = read_json(path, RunFolderError)
    if not isinstance(meta, dict):
        raise RunFolderError(f"{path}: expected a JSON object, got {type(meta).__name__}")
    return meta
