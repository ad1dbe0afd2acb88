"""tools/test_durations.py reads pytest's --durations lines and rewrites tests/slow.txt's measured
part; tests/conftest.py marks what slow.txt lists (issue 19 item 5)."""

import importlib.util
from pathlib import Path

import pytest
from slow_list import SLOW_LIST, slow_prefixes

TOOL = Path(__file__).resolve().parents[1] / "tools" / "test_durations.py"
_spec = importlib.util.spec_from_file_location("test_durations_tool_module", TOOL)
tool = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(tool)

LOG = """
============================= slowest durations ==============================
12.50s call     tests/a/test_x.py::test_big[1-2]
0.75s setup    tests/a/test_x.py::test_big[1-2]
3.00s call     tests/a/test_x.py::test_small
2.50s setup    tests/a/test_x.py::test_small
0.10s teardown tests/b/test_y.py::test_quick
"""


def test_durations_add_up_per_test():
    d = tool.parse_durations(LOG)
    assert d == pytest.approx({"tests/a/test_x.py::test_big[1-2]": 13.25,
                               "tests/a/test_x.py::test_small": 5.5,
                               "tests/b/test_y.py::test_quick": 0.1})


def test_update_slow_keeps_the_hand_entries_and_lists_the_measured(tmp_path):
    path = tmp_path / "slow.txt"
    path.write_text("# head\ntests/c/test_z.py\n\n" + tool.MEASURED + "\ntests/old.py::gone\n")
    tool.update_slow(path, tool.parse_durations(LOG), threshold=5.0)
    assert slow_prefixes(path) == ("tests/c/test_z.py", "tests/a/test_x.py::test_big[1-2]",
                                   "tests/a/test_x.py::test_small")
    text = tool.markdown(tool.parse_durations(LOG), "a log", 5.0)
    assert "3 tests timed" in text and "2 over 5 s" in text
    assert text.index("test_big[1-2]") < text.index("test_small")  # slowest first


def test_every_listed_slow_entry_names_an_existing_file():
    root = SLOW_LIST.parents[1]
    missing = [p for p in slow_prefixes() if not (root / p.split("::")[0]).is_file()]
    assert not missing, f"tests/slow.txt names files that are not there: {missing}"


def test_listed_tests_are_marked_slow(request):
    # this file is not listed: its tests stay in the default selection
    assert request.node.get_closest_marker("slow") is None
    assert any(p.startswith("tests/studies/") for p in slow_prefixes())
