"""Helpers of the campaign, studies and report tests: the tiny campaign (seconds), store
comparison, CLI runs."""

from __future__ import annotations

import os
import sqlite3
import subprocess
import sys
from pathlib import Path

HERE = Path(__file__).parent
TINY = HERE / "campaign" / "tiny.toml"
SRC = HERE.parent / "src"
VOLATILE = {"results": ("wall_s",), "draws": ("wall_s", "finished_utc")}
"""Columns that hold wall-clock values; every other stored value is seed-determined."""


def store_content(path) -> dict:
    """Every table of a store as sorted rows, wall-clock columns and the creation time out."""
    con = sqlite3.connect(str(path))
    out = {}
    for (table,) in con.execute("SELECT name FROM sqlite_master WHERE type='table'"):
        cols = [r[1] for r in con.execute(f"PRAGMA table_info({table})")]
        keep = [c for c in cols if c not in VOLATILE.get(table, ())]
        rows = con.execute(f"SELECT {', '.join(keep)} FROM {table}").fetchall()
        if table == "meta":
            rows = [r for r in rows if r[0] != "created_utc"]
        out[table] = sorted(rows, key=repr)
    con.close()
    return out


def cli(*args, timeout=300, check=False):
    """Run ``flybyinv ARGS`` in a fresh interpreter; return the CompletedProcess."""
    env = {**os.environ, "PYTHONPATH": str(SRC), "FLYBYINV_NUM_THREADS": "1",
           "NUMBA_NUM_THREADS": "1"}
    code = "import sys; from flybyinv.cli import main; sys.exit(main(sys.argv[1:]))"
    return subprocess.run([sys.executable, "-c", code, *map(str, args)], env=env,
                          capture_output=True, text=True, timeout=timeout, check=check)




def stored_draws(store) -> int:
    """Draws in the store now (0 before it exists), read while a campaign may be writing."""
    try:
        con = sqlite3.connect(str(store), timeout=1)
        try:
            return con.execute("SELECT COUNT(*) FROM draws").fetchone()[0]
        finally:
            con.close()
    except sqlite3.Error:  # not created yet
        return 0
