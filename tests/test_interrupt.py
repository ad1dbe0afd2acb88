"""A Ctrl-C stops the suite (issue 19 item 5): SIGINT to a pytest session whose test is inside
``flybyinv.cli.main`` (which answers a KeyboardInterrupt with exit code 130) ends the session with
pytest's "interrupted" code 2, and the next test does not run (``tests/sigint_guard.py``)."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

TESTS = Path(__file__).parent
SRC = TESTS.parent / "src"

SESSION = '''
import time
from pathlib import Path

from flybyinv import cli
from flybyinv.cli import scenarios

HERE = Path(__file__).parent


def test_inside_the_cli(monkeypatch):
    def slow(args):
        (HERE / "started").write_text("")
        time.sleep(60)
        return 0
    monkeypatch.setattr(scenarios, "run", slow)
    assert cli.main(["scenarios"]) in (0, 130)


def test_next():
    (HERE / "next-ran").write_text("")
'''


def _interrupted_session(tmp_path: Path, guard: bool):
    (tmp_path / "test_session.py").write_text(SESSION)
    env = {**os.environ, "PYTHONPATH": os.pathsep.join([str(SRC), str(TESTS)])}
    cmd = [sys.executable, "-m", "pytest", "-q", "-p", "no:cacheprovider", "-o", "addopts=",
           *(["-p", "sigint_guard"] if guard else []), "test_session.py"]
    proc = subprocess.Popen(cmd, cwd=tmp_path, env=env, stdout=subprocess.PIPE,
                            stderr=subprocess.STDOUT, text=True)
    deadline = time.monotonic() + 120
    while not (tmp_path / "started").exists():
        if proc.poll() is not None or time.monotonic() > deadline:
            proc.kill()
            pytest.fail(f"the session did not start its test: {proc.communicate()[0]}")
        time.sleep(0.05)
    proc.send_signal(signal.SIGINT)
    try:
        out = proc.communicate(timeout=60)[0]
    except subprocess.TimeoutExpired:
        proc.kill()
        pytest.fail("the session did not stop within 60 s of SIGINT")
    return proc.returncode, out, (tmp_path / "next-ran").exists()


def test_one_sigint_stops_the_session(tmp_path):
    rc, out, next_ran = _interrupted_session(tmp_path, guard=True)
    assert rc == 2, out
    assert not next_ran, out


def test_without_the_guard_the_session_runs_on(tmp_path):
    # the cause, shown: cli.main answers the interrupt with 130 and pytest goes to the next test
    rc, out, next_ran = _interrupted_session(tmp_path, guard=False)
    assert next_ran and rc == 0, out
