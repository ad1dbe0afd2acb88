"""Fixtures for optional test inputs: in CI (env ``CI`` set) a missing one fails, elsewhere it skips
with a visible reason (``pytest -ra`` lists it). The README says what they need."""

from __future__ import annotations

import importlib
from pathlib import Path

import pytest
from _camp import TINY
from optional_inputs import missing
from sigint_guard import pytest_configure, pytest_runtest_protocol  # noqa: F401 (hooks)
from slow_list import slow_prefixes

SHARED_DATA = Path(__file__).resolve().parents[1] / ".." / "shared" / "data"
"""Shape models (``apophis_radar_v233s7.obj``, ``apophis_1014.obj``) beside the repository."""
def pytest_collection_modifyitems(config, items):
    """Mark ``slow`` every test whose node id (relative to the repository) starts with an entry
    of ``tests/slow.txt``; the default selection (``-m 'not slow'`` in pyproject) skips them."""
    prefixes = slow_prefixes()
    root = Path(config.rootpath)
    for item in items:
        rel = Path(item.path).resolve().relative_to(root).as_posix()
        nodeid = rel + item.nodeid[item.nodeid.index("::"):] if "::" in item.nodeid else rel
        if nodeid.startswith(prefixes):
            item.add_marker(pytest.mark.slow)


@pytest.fixture(scope="session")
def shared_data() -> Path:
    """The shape-model folder ``../shared/data`` next to the repository."""
    if not SHARED_DATA.is_dir():
        missing(f"shape-model data folder {SHARED_DATA.resolve()} not present")
    return SHARED_DATA


@pytest.fixture(scope="session")
def rtree():
    """The ``rtree`` module (trimesh's ray queries need it; in the ``test`` extra)."""
    try:
        return importlib.import_module("rtree")
    except ImportError:
        missing("rtree not installed (pip install -e '.[test]')")


# --- the tiny campaign and its reference store: campaign/, report/ and studies/ tests ------------

@pytest.fixture(scope="session")
def tiny():
    from flybyinv.campaign.spec import load_campaign
    return load_campaign(TINY)


@pytest.fixture(scope="session")
def reference_store(tiny, tmp_path_factory):
    """The tiny campaign run in this process, one draw after another."""
    from flybyinv.campaign.executors import SequentialExecutor
    from flybyinv.campaign.run import run_campaign

    path = tmp_path_factory.mktemp("ref") / "ref.sqlite"
    run_campaign(tiny, path, executor=SequentialExecutor(), progress=False)
    return path
