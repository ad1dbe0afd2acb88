"""One Ctrl-C stops the suite, even when the code under test swallows the KeyboardInterrupt.

Why the suite ran on after SIGINT (issue 19 item 5): many tests call ``flybyinv.cli.main([...])``
in-process, and ``main`` turns a KeyboardInterrupt into exit code 130 (what a user of the command
wants). A Ctrl-C that lands inside such a call is therefore answered "130" and the test goes on
(its assertion fails or passes); pytest never sees the interrupt and runs the next test.

This plugin (loaded by ``tests/conftest.py``) wraps Python's SIGINT handler: it notes the signal,
then raises KeyboardInterrupt as before. After each test, if a SIGINT came, the session stops
(``session.shouldstop``: pytest exits with code 2, "Interrupted"). A KeyboardInterrupt a test
raises itself (``tests/report/test_report_faults.py``) is not a signal and stops nothing."""

from __future__ import annotations

import signal
import threading

import pytest

_SEEN: list[int] = []


def _on_sigint(signum, frame):
    _SEEN.append(signum)
    raise KeyboardInterrupt


def pytest_configure(config):
    if threading.current_thread() is threading.main_thread():
        signal.signal(signal.SIGINT, _on_sigint)


@pytest.hookimpl(wrapper=True)
def pytest_runtest_protocol(item, nextitem):
    try:
        return (yield)
    finally:
        if _SEEN:
            item.session.shouldstop = "SIGINT (Ctrl-C) during the test"
