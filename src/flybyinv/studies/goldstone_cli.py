"""The realistic plan end to end, as a user runs it (issue 16): for each seed,
``flybyinv simulate apophis-2029-goldstone --seed S`` then ``flybyinv invert`` on its two track
files with no method flags, each in a child process (``python -m flybyinv.cli``), so the times
include an interpreter start. Writes ``results.json`` and ``README.md`` to ``--out``.

    python -m flybyinv.studies.goldstone_cli [--seeds 1 2 3 4 5] [--out docs/studies/goldstone-cli]
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np


def _flybyinv(argv: list[str], capture: bool = False) -> subprocess.CompletedProcess:
    """``flybyinv <argv>`` in a child process, as a user runs it (studies/ do not import cli/)."""
    r = subprocess.run([sys.executable, "-m", "flybyinv.cli", *argv], check=False,
                       capture_output=capture, text=True)
    if capture and r.stderr:
        sys.stderr.write(r.stderr)        # what the user would see; stdout is the JSON
    return r


def one(seed: int, work: Path) -> dict:
    run = work / f"s{seed}"
    t0 = time.perf_counter()
    assert _flybyinv(["simulate", "apophis-2029-goldstone", "--out", str(run), "--seed",
                      str(seed), "--quiet"]).returncode == 0
    t_sim = time.perf_counter() - t0
    t0 = time.perf_counter()
    r = _flybyinv(["invert", str(run / "observations_radar.ecsv"),
                   str(run / "observations_attitude.ecsv"), "--body", str(run / "truth.json"),
                   "--json"], capture=True)
    t_inv = time.perf_counter() - t0
    rc = r.returncode
    res = json.loads(r.stdout)
    out = {"seed": seed, "exit_code": rc, "simulate_s": t_sim, "invert_s": t_inv}
    for fam in ("inertia", "com_offset"):
        est = res[fam]
        sigma = np.sqrt(np.diag(est["covariance"]))
        z = (np.array(est["x"]) - np.array(est["truth"])) / sigma
        out[fam] = {"method": est["method"], "trusted": est["trusted"], "status": est["status"],
                    "z": z.tolist(), "sigma": sigma.tolist(),
                    "torque_degree": est.get("torque_degree")}
    return out


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", type=int, nargs="+", default=[1, 2, 3, 4, 5])
    ap.add_argument("--out", default="docs/studies/goldstone-cli")
    args = ap.parse_args(argv)
    with tempfile.TemporaryDirectory() as work:
        rows = [one(s, Path(work)) for s in args.seeds]
    folder = Path(args.out)
    folder.mkdir(parents=True, exist_ok=True)
    (folder / "results.json").write_text(json.dumps(rows, indent=1))
    lines = [("# `flybyinv simulate apophis-2029-goldstone --seed S` then `flybyinv invert` on its "
             "two track files, no method flags"), "",
             f"`python -m flybyinv.studies.goldstone_cli --seeds {' '.join(map(str, args.seeds))}`",
             "", ("| seed | exit | inertia trusted | max |z| ratios | offset trusted | max |z| "
             "offset | offset σ (m) | invert (s) |"), "|---|---|---|---|---|---|---|---|"]
    for r in rows:
        i, c = r["inertia"], r["com_offset"]
        lines.append(f"| {r['seed']} | {r['exit_code']} | {i['trusted']} | "
                     f"{max(map(abs, i['z'])):.2f} | {c['trusted']} | "
                     f"{max(map(abs, c['z'])):.2f} | {', '.join(f'{s:.2f}' for s in c['sigma'])}"
                     f" | {r['invert_s']:.1f} |")
    (folder / "README.md").write_text("\n".join(lines) + "\n")
    print("\n".join(lines))


if __name__ == "__main__":
    main()
