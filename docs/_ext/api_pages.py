"""The API reference's pages, written at each build: one page per module of the package.

On ``builder-inited`` it lists every module under the package's folder (``pkgutil``; the
packages are imported for their path, the modules are left to autodoc) and writes
``docs/api/<module>.rst`` for each: its ``automodule`` and, for a package, a toctree of its
modules. A page is rewritten only when its text changes, a page of a module that is gone
is removed, so the tree follows the package with no upkeep. ``__main__`` is left out: it
runs the command line when imported.
"""

from __future__ import annotations

import importlib
import pkgutil
from pathlib import Path

PACKAGE = "sns_vs_qp"
SKIP = frozenset({f"{PACKAGE}.__main__"})


def module_tree(package: str) -> dict[str, list[str]]:
    """Every module under ``package``, each mapped to its modules (empty for a plain module)."""
    tree: dict[str, list[str]] = {}
    pending = [package]
    while pending:
        name = pending.pop()
        module = importlib.import_module(name)
        children = []
        for info in pkgutil.iter_modules(getattr(module, "__path__", []), name + "."):
            if info.name in SKIP:
                continue
            children.append(info.name)
            if info.ispkg:
                pending.append(info.name)
            else:
                tree[info.name] = []
        tree[name] = sorted(children)
    return dict(sorted(tree.items()))


def page(name: str, children: list[str]) -> str:
    """The reST of one module's page: title, ``automodule`` and the toctree of its modules."""
    lines = [name, "=" * len(name), "", f".. automodule:: {name}", ""]
    if children:
        lines += [".. toctree::", "   :maxdepth: 1", ""] + [f"   {child}" for child in children] + [""]
    return "\n".join(lines)


def write_pages(app) -> None:
    """Write the pages into ``<srcdir>/api`` and remove those of modules that are gone."""
    folder = Path(app.srcdir) / "api"
    tree = module_tree(PACKAGE)
    for name, children in tree.items():
        path = folder / f"{name}.rst"
        text = page(name, children)
        if not path.exists() or path.read_text(encoding="utf-8") != text:
            path.write_text(text, encoding="utf-8")
    for path in folder.glob(f"{PACKAGE}*.rst"):
        if path.stem not in tree:
            path.unlink()


def setup(app):
    app.connect("builder-inited", write_pages)
    return {"parallel_read_safe": True, "parallel_write_safe": True}
