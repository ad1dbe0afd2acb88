"""The realistic plan end to end, as a user runs it (issue 16): for each seed,
``flybyinv simulate apophis-2029-goldstone --seed S`` then ``flybyinv invert`` on its two track
files with no method flags. Writes ``results.json`` and ``README.md`` to ``--out``.

    python bench/study_goldstone_cli.py [--seeds 1 2 3 4 5] [--out docs/studies/goldstone-cli]
"""

from __future__ import annotations

import argparse
import contextlib
import io
import json
import tempfile
import time
from pathlib import Path

import numpy as np

from flybyinv.cli import main


def one(seed: int, work: Path) -> dict:
    run = work / f"s{seed}"
    t0 = time.perf_counter()
    assert main(["simulate", "apophis-2029-goldstone", "--out", str(run), "--seed", str(seed),
                 "--quiet"]) == 0
    t_sim = time.perf_counter() - t0
    buf = io.StringIO()
    t0 = time.perf_counter()
    with contextlib.redirect_stdout(buf):
        rc = main(["invert", str(run / "observations_radar.ecsv"),
                   str(run / "observations_attitude.ecsv"), "--body", str(run / "truth.json"),
                   "--json"])
    t_inv = time.perf_counter() - t0
    res = json.loads(buf.getvalue())
    out = {"seed": seed, "exit_code": rc, "simulate_s": t_sim, "invert_s": t_inv}
    for fam in ("inertia", "com_offset"):
        est = res[fam]
        sigma = np.sqrt(np.diag(est["covariance"]))
        z = (np.array(est["x"]) - np.array(est["truth"])) / sigma
        out[fam] = {"method": est["method"], "trusted": est["trusted"], "status": est["status"],
                    "z": z.tolist(), "sigma": sigma.tolist(),
                    "torque_degree": est.get("torque_degree")}
    return out


def main_():
    ap = argparse.ArgumentParser()
    ap.add_argument("--seeds", type=int, nargs="+", default=[1, 2, 3, 4, 5])
    ap.add_argument("--out", default="docs/studies/goldstone-cli")
    args = ap.parse_args()
    with tempfile.TemporaryDirectory() as work:
        rows = [one(s, Path(work)) for s in args.seeds]
    folder = Path(args.out)
    folder.mkdir(parents=True, exist_ok=True)
    (folder / "results.json").write_text(json.dumps(rows, indent=1))
    lines = [("# `flybyinv simulate apophis-2029-goldstone --seed S` then `flybyinv invert` on its "
             "two track files, no method flags"), "",
             f"`python bench/study_goldstone_cli.py --seeds {' '.join(map(str, args.seeds))}`",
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
    main_()
