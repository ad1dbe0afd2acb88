"""Start-up cost: the same job twice in fresh processes sharing one new numba cache folder.

``core/_jit.py`` compiles every kernel with ``cache=True`` so that a second process "starts
computing in about a second". Each job below runs in a new Python process, twice, with
``NUMBA_CACHE_DIR`` pointing at a new, empty temporary folder for both runs: the first run compiles
and writes the cache, the second loads it. Reported: wall time of each process, their ratio, and for
the propagate job the child's own breakdown (imports, first calls = compilation or cache loading,
the same calls again = pure computation).

Jobs:

* ``cli body``: ``flybyinv body apophis-like --n-points 20000 --json`` (shape filling kernels);
* ``propagate``: a short script that builds the benchmark ellipsoid (``_common.ellipsoid_body``) and
  calls ``propagate`` once per model/integrator pair (mass moments and direct sum, RK4 and
  DOP853), i.e. every dynamics kernel including the ones that call the parallel direct sum, then
  each call again (best of two): the difference is the compile / cache-load overhead.

    python bench/bench_startup.py [--runs 2]
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent

PROPAGATE_JOB = r"""
import json, sys, time
t0 = time.perf_counter()
sys.path.insert(0, {bench!r})
from _common import ellipsoid_body, paper_initial
from flybyinv.dynamics import DOP853, RK4, DirectSumGravity, MassMomentGravity, propagate
t_import = time.perf_counter() - t0
body, ini = ellipsoid_body(20000), paper_initial()
jobs = [(MassMomentGravity(4), DOP853(rtol=1e-13), 1e4), (MassMomentGravity(4), RK4(5.0), 1e3),
        (DirectSumGravity(), DOP853(rtol=1e-13), 300.0), (DirectSumGravity(), RK4(5.0), 50.0)]
def run(job):
    t = time.perf_counter()
    propagate(body, ini, job[2], gravity=job[0], integrator=job[1])
    return time.perf_counter() - t
first = [run(job) for job in jobs]
again = [min(run(job), run(job)) for job in jobs]
print(json.dumps(dict(import_s=t_import, first_s=first, again_s=again,
                      first_result_s=t_import + first[0], total_s=time.perf_counter() - t0)))
"""


def _flybyinv_cmd():
    exe = Path(sys.executable).with_name("flybyinv")
    if exe.exists():
        return [str(exe)]
    return [sys.executable, "-c", "import sys; from flybyinv.cli import main; sys.exit(main())"]


JOBS = {
    "cli body": _flybyinv_cmd() + ["body", "apophis-like", "--n-points", "20000", "--json"],
    "propagate": [sys.executable, "-c", PROPAGATE_JOB.format(bench=str(HERE))],
}


def _run(cmd, env):
    t0 = time.perf_counter()
    p = subprocess.run(cmd, check=False, env=env, capture_output=True, text=True)
    wall = time.perf_counter() - t0
    return wall, p


def _describe_failure(p):
    if p.returncode < 0:
        try:
            why = signal.Signals(-p.returncode).name
        except ValueError:
            why = f"signal {-p.returncode}"
    else:
        why = f"exit status {p.returncode}"
    tail = "\n".join(("      " + line) for line in p.stderr.strip().splitlines()[-6:])
    return f"FAILED ({why})\n{tail}"


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--runs", type=int, default=2, help="processes per job (first one compiles)")
    ap.add_argument("--keep", action="store_true", help="keep the temporary cache folders")
    args = ap.parse_args()
    print(f"python {sys.version.split()[0]}, {os.cpu_count()} CPUs, load average "
          + " ".join(f"{v:.2f}" for v in os.getloadavg()))
    failed = False
    for name, cmd in JOBS.items():
        cache = tempfile.mkdtemp(prefix="flybyinv-numba-")
        env = dict(os.environ, NUMBA_CACHE_DIR=cache)
        shown = " ".join(cmd) if name != "propagate" else "python -c <propagate script>"
        print(f"\n{name}: {shown}\n  NUMBA_CACHE_DIR={cache} (new, empty)")
        walls = []
        for k in range(args.runs):
            wall, p = _run(cmd, env)
            label = "compiling" if k == 0 else "cached"
            size = sum(f.stat().st_size for f in Path(cache).rglob("*") if f.is_file())
            if p.returncode != 0:
                failed = True
                print(f"  run {k + 1} ({label}): {wall:7.2f} s  " + _describe_failure(p))
                continue
            walls.append(wall)
            extra = ""
            if name == "propagate":
                info = json.loads(p.stdout.strip().splitlines()[-1])
                load = sum(max(0.0, a - b) for a, b in zip(info["first_s"], info["again_s"]))
                extra = (f"\n      imports {info['import_s']:.2f} s; first call of each job "
                         + ", ".join(f"{v:.2f}" for v in info["first_s"]) + " s; again "
                         + ", ".join(f"{v:.3f}" for v in info["again_s"]) + " s"
                         f"\n      -> compile/load overhead {load:.2f} s, first result "
                         f"{info['first_result_s']:.2f} s after the imports started")
            elif name == "cli body":
                n = json.loads(p.stdout)["n_points"]
                extra = f"  [{n} mass points]"
            print(f"  run {k + 1} ({label}): {wall:7.2f} s wall, cache {size / 1e6:.1f} MB{extra}")
        if len(walls) == args.runs and args.runs > 1:
            print(f"  first / second = {walls[0] / walls[1]:.1f} x  (target: second run starts "
                  "computing in about a second)")
        if not args.keep:
            shutil.rmtree(cache, ignore_errors=True)
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
