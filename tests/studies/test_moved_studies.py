"""The studies that were ``bench/study_*.py`` live in :mod:`flybyinv.studies` (issue 19 item 3):
each imports and has a ``main`` (``python -m flybyinv.studies.<name>``), and no module of the
package or of ``bench/`` imports test code (set-up a study and a test share sits in ``src/``)."""

import ast
import importlib
from pathlib import Path

import pytest

import flybyinv

ROOT = Path(__file__).resolve().parents[2]
PKG = Path(flybyinv.__file__).parent
TESTS = ROOT / "tests"

MOVED = ["aime_lumpy", "batch_goldstone", "batch_measured", "estimators", "goldstone_cli",
         "interior_crb", "interior_hypotheses", "interior_shape", "interior_shape_sigma",
         "interior_truth", "spin_change_sweep"]
"""The former ``bench/study_<name>.py`` (``study_spin_change`` is ``spin_change_sweep``: the
sweep's logic was already :mod:`flybyinv.studies.spin_change`)."""


@pytest.mark.parametrize("name", MOVED)
def test_moved_study_imports_and_has_a_main(name):
    mod = importlib.import_module(f"flybyinv.studies.{name}")
    assert callable(getattr(mod, "main", None)), f"flybyinv.studies.{name} has no main()"


def test_importing_a_study_leaves_the_environment_alone():
    # a study that set NUMBA_NUM_THREADS at import changed the numba thread count of the test
    # worker that imported it, and every parallel kernel after it failed (found in CI)
    import json
    import subprocess
    import sys

    code = ("import json, os; before = dict(os.environ); import importlib; "
            f"[importlib.import_module('flybyinv.studies.' + n) for n in {MOVED!r}]; "
            "print(json.dumps(sorted(k for k in set(before) | set(os.environ) "
            "if before.get(k) != os.environ.get(k))))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True, timeout=300)
    assert json.loads(out.stdout.strip().splitlines()[-1]) == []


def test_no_study_left_in_bench():
    assert not sorted(p.name for p in (ROOT / "bench").glob("study_*.py"))


def _test_code_names():
    """Top-level import names that resolve to test code: ``tests`` and every module directly in
    a folder of ``tests/`` (what a ``sys.path`` insert of that folder makes importable)."""
    return {"tests"} | {p.stem for p in TESTS.rglob("*.py") if p.stem != "__init__"}


def _offences(path: Path, test_names: set) -> list[str]:
    out = []
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.Import):
            mods = [a.name for a in node.names]
        elif isinstance(node, ast.ImportFrom) and not node.level:
            mods = [node.module or ""]
        elif isinstance(node, ast.Call) and isinstance(node.func, ast.Attribute) and \
                node.func.attr in ("insert", "append") and "sys.path" in ast.unparse(
                    node.func.value) and "tests" in ast.unparse(node):
            out.append(f"{path}:{node.lineno} puts tests/ on sys.path")
            continue
        else:
            continue
        out += [f"{path}:{node.lineno} imports {m}" for m in mods
                if m.split(".")[0] in test_names]
    return out


def test_no_module_in_src_or_bench_imports_test_code():
    names = _test_code_names()
    files = sorted(PKG.rglob("*.py")) + sorted((ROOT / "bench").rglob("*.py"))
    bad = [o for p in files for o in _offences(p, names)]
    assert not bad, "\n".join(bad)


def test_the_check_finds_a_planted_test_import(tmp_path):
    f = tmp_path / "m.py"
    f.write_text("import sys\nsys.path.insert(0, 'tests/interior')\n"
                 "from test_end_to_end import peanut_mesh\n")
    assert len(_offences(f, _test_code_names())) == 2
    f.write_text("from flybyinv.body.example_meshes import peanut_mesh\n")
    assert _offences(f, _test_code_names()) == []
