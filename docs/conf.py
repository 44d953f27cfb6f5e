"""Sphinx configuration: the user guide (MyST Markdown) and the API reference of sns_vs_qp.

Built by ``tox -e docs`` as ``sphinx-build -W -n --keep-going``: every warning is an error and
every cross-reference must resolve. Nothing is fetched at build time: the Python inventory is
the committed ``_inventories/python-3.11.inv``; the few third-party types are listed in
``nitpick_ignore_regex`` below.
"""

import sys
from pathlib import Path

import sns_vs_qp

sys.path.insert(0, str(Path(__file__).parent / "_ext"))

project = "sns_vs_qp"
author = "the sns_vs_qp authors"
copyright = "the sns_vs_qp authors"
release = version = sns_vs_qp.__version__

extensions = [
    "myst_parser",
    "sphinx.ext.autodoc",
    "sphinx.ext.intersphinx",
    "sphinx.ext.mathjax",
    "numpydoc",
    "api_pages",
]

source_suffix = {".rst": "restructuredtext", ".md": "markdown"}
root_doc = "index"
exclude_patterns = ["_build", "_inventories", "_ext"]
html_theme = "furo"
html_title = f"sns_vs_qp {release}"

nitpicky = True

# autodoc: every module's own members that have a docstring (private helpers too: the
# docstrings of the compiled kernel and of the solvers name them), in source order.
autodoc_default_options = {"members": True, "private-members": True, "member-order": "bysource"}
autodoc_typehints = "signature"

# numpydoc: autodoc lists the members, numpydoc only renders the sections.
numpydoc_show_class_members = False
numpydoc_xref_param_type = False

# Cross-references into the standard library resolve against the committed inventory
# (objects.inv of the Python 3.11 documentation, as Debian's python3.11-doc ships it); no
# inventory is downloaded.
intersphinx_mapping = {"python": ("https://docs.python.org/3.11", "_inventories/python-3.11.inv")}

# The third-party types of the signatures (numpy arrays and generators, pandas frames,
# pinocchio models, qpsolvers problems), which no committed inventory covers; and the type
# variable of problem_sets.parameters.with_overrides, which numpydoc cannot document.
nitpick_ignore_regex = [
    ("py:class", r"(np|numpy|pandas|pinocchio|qpsolvers)\..*"),
]
nitpick_ignore = [("py:class", "sns_vs_qp.problem_sets.parameters.P")]

myst_heading_anchors = 3
myst_enable_extensions = ["dollarmath"]  # the guide writes math as $...$ and $$...$$


def _no_signature_for_data(app, what, name, obj, options, signature, return_annotation):
    """Keep a module-level value without a signature.

    numpydoc gives a signature to any callable it documents, a type alias such as
    ``Chunks = list[tuple[str, list]]`` too, and autodoc of Sphinx 9.0 fails on a signature
    handed to an object that has none (the value is then left out with a warning). Answering
    first with a result that is not a signature keeps the value as autodoc makes it.
    """
    if what in ("data", "type") and signature is None:
        return (None, None)
    return None


def setup(app):
    app.connect("autodoc-process-signature", _no_signature_for_data, priority=400)
