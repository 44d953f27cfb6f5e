"""The library is light to import: ``import sns_vs_qp`` loads none of the experiments' and the
report's packages, no robot model and no QP backend; numba comes with the first use of
``sns-fast``."""

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
#: What a controller that imports the library must not pay for.
HEAVY = ("pandas", "matplotlib", "jinja2", "dask", "distributed", "pinocchio", "numba", "qpsolvers", "osqp")


def _loaded_after(code: str) -> list[str]:
    """The modules of :data:`HEAVY` loaded in a fresh interpreter after running ``code``."""
    script = f"import json, sys\n{code}\nprint(json.dumps([m for m in {HEAVY!r} if m in sys.modules]))"
    env = {**os.environ, "PYTHONPATH": os.pathsep.join([str(ROOT), os.environ.get("PYTHONPATH", "")])}
    done = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, env=env, timeout=300,
                          check=True)
    return json.loads(done.stdout.splitlines()[-1])


def test_import_loads_none_of_the_heavy_packages():
    assert _loaded_after("import sns_vs_qp; sns_vs_qp.method_names()") == []


@pytest.mark.slow
def test_numba_comes_with_the_first_use_of_sns_fast():
    loaded = _loaded_after(
        "import sns_vs_qp\n"
        "from sns_vs_qp.methods.sns import fast\n"
        "assert 'numba' not in sys.modules\n"
        "sns_vs_qp.warm_up('sns-fast')"
    )
    assert loaded == ["numba"]
