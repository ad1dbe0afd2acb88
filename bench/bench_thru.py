"""Issue 23's last two targets against the code of a baseline revision, in the same run.

1. one ``linear`` draw on the paper window (``execute_draw``: observation + fit, one thread;
   target <= 0.15 s);
2. the paper's PSO centre-of-mass fit (``paper-pso-offset`` of the built-in
   ``paper-section-3.3``) on each of the six configurations it runs on, one draw each by default
   (the campaign's cost is ~100 times this per configuration).

The baseline is the source tree of ``--baseline`` (a git revision, default the commit before
this work), extracted with ``git archive`` into a temporary folder. Two worker processes, one
per tree, each with one thread (numba and BLAS, as a campaign worker), run the same draws of the
same truth (simulated once); the rounds alternate between them, so both see the same machine
load, and the ratio baseline / new is printed with the load (``uptime``). The answers of the two
trees are compared: ``linear`` in units of its sigma, the offset fit against the scatter of its
errors over the draws (the offset PSO gives no sigma).

    python bench/bench_thru.py                       # ~2 min on 2 cores, + the truth (~40 s)
    python bench/bench_thru.py --linear-draws 12 --offset-draws 4 --baseline 30d5a78
"""

from __future__ import annotations

import argparse
import json
import os
import pickle
import subprocess
import sys
import tempfile
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
OFFSET = "paper-pso-offset"
THREADS = {"OPENBLAS_NUM_THREADS": "1", "OMP_NUM_THREADS": "1", "MKL_NUM_THREADS": "1",
           "NUMBA_NUM_THREADS": "1", "FLYBYINV_NUM_THREADS": "1"}


def _load() -> str:
    one, five, _ = os.getloadavg()
    return f"load {one:.1f} {five:.1f}"


def worker(payload_file: str) -> None:
    """Read ``[kind, index]`` lines, answer one JSON line per draw (wall time and answers)."""
    import warnings

    from flybyinv.campaign.draw import execute_draw

    warnings.simplefilter("ignore")
    payloads = pickle.loads(Path(payload_file).read_bytes())
    for line in sys.stdin:
        kind, i = json.loads(line)
        t0 = time.perf_counter()
        r = execute_draw(payloads[kind][i])
        wall = time.perf_counter() - t0
        e = r["estimates"][0]
        print(json.dumps({"wall": wall, "x": e["x"], "sigma": e["sigma"], "error": e["error"],
                          "status": e["status"]}), flush=True)


class Worker:
    def __init__(self, src: Path, payload_file: Path):
        env = {**os.environ, **THREADS, "PYTHONPATH": str(src)}
        self.p = subprocess.Popen([sys.executable, __file__, "--worker", str(payload_file)],
                                  stdin=subprocess.PIPE, stdout=subprocess.PIPE, text=True,
                                  env=env, cwd=str(REPO))

    def run(self, kind, i) -> dict:
        self.p.stdin.write(json.dumps([kind, i]) + "\n")
        self.p.stdin.flush()
        line = self.p.stdout.readline()
        if not line:
            raise RuntimeError("a benchmark worker died")
        return json.loads(line)

    def close(self):
        self.p.stdin.close()
        self.p.wait()


def _payloads(tmp: Path, n_linear: int, n_offset: int) -> tuple[dict, list]:
    from flybyinv.campaign import load_campaign
    from flybyinv.campaign.run import _payloads as campaign_payloads
    from flybyinv.campaign.truth import simulate_truth, write_truth_file

    camp = load_campaign("paper-section-3.3")
    print(f"simulating the truth of {camp.name} ... ({_load()})", flush=True)
    truth, _, windows = simulate_truth(camp, 0)
    tf = str(write_truth_file(truth, tmp / "truth.npz"))
    names = [c.name for c in camp.configurations]
    by_conf: dict = {}
    for p in campaign_payloads(camp, {0: windows}, {0: tf}, set()):
        by_conf.setdefault(p["configuration"], []).append(p)
    out = {"linear": [], "offset": []}
    # one estimator per draw (the draw's noise is its first SeedSequence child either way)
    for p in by_conf[names.index("baseline")][:n_linear + 1]:  # +1: the warm-up draw
        out["linear"].append({**p, "estimators": [e for e in p["estimators"] if e[0] == "linear"]})
    confs = []
    for c, ps in sorted(by_conf.items()):
        if any(e[0] == OFFSET for e in ps[0]["estimators"]):
            confs.append(names[c])
            for p in ps[:n_offset]:
                out["offset"].append({**p, "estimators": [e for e in p["estimators"]
                                                          if e[0] == OFFSET]})
    return out, confs


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--baseline", default="30d5a78", help="git revision of the baseline tree")
    ap.add_argument("--linear-draws", type=int, default=8)
    ap.add_argument("--offset-draws", type=int, default=1, help="per configuration")
    args = ap.parse_args()
    with tempfile.TemporaryDirectory() as td:
        tmp = Path(td)
        old_src = tmp / "baseline"
        old_src.mkdir()
        archive = subprocess.run(["git", "-C", str(REPO), "archive", args.baseline, "src"],
                                 check=True, capture_output=True).stdout
        subprocess.run(["tar", "-x", "-C", str(old_src)], input=archive, check=True)
        payloads, confs = _payloads(tmp, args.linear_draws, args.offset_draws)
        pf = tmp / "payloads.pkl"
        pf.write_bytes(pickle.dumps(payloads))
        workers = {"baseline": Worker(old_src / "src", pf), "new": Worker(REPO / "src", pf)}
        try:
            _report(workers, payloads, confs, args)
        finally:
            for w in workers.values():
                w.close()


def _report(workers, payloads, confs, args) -> None:
    import numpy as np

    print(f"warming both trees (numba kernels) ... ({_load()})", flush=True)
    for w in workers.values():
        w.run("linear", 0)
        w.run("offset", 0)
    lin = {k: [] for k in workers}
    for i in range(1, len(payloads["linear"])):
        for k, w in (list(workers.items()) if i % 2 else list(workers.items())[::-1]):
            lin[k].append(w.run("linear", i))
    t = {k: np.array([r["wall"] for r in v]) for k, v in lin.items()}
    dev = max(float(np.max(np.abs(np.subtract(a["x"], b["x"])) / np.array(b["sigma"])))
              for a, b in zip(lin["new"], lin["baseline"]))
    print(f"[1] one linear draw, paper window, one thread ({len(t['new'])} draws, interleaved; "
          f"{_load()}):\n    new best {t['new'].min():.3f} s, median {np.median(t['new']):.3f} s;"
          f" baseline best {t['baseline'].min():.3f} s, median {np.median(t['baseline']):.3f} s;"
          f" ratio baseline/new {t['baseline'].min() / t['new'].min():.2f}x (best), "
          f"{np.median(t['baseline'] / t['new']):.2f}x (median per draw); target <= 0.15 s\n"
          f"    answers: max |x_new - x_baseline| = {dev:.2e} sigma")
    off = {k: [] for k in workers}
    for i in range(len(payloads["offset"])):
        for k, w in workers.items():
            off[k].append(w.run("offset", i))
    n = args.offset_draws
    print(f"[2] paper-pso-offset, {n} draw(s) in each of its {len(confs)} configurations "
          f"({_load()}):")
    tot = {k: 0.0 for k in workers}
    for j, name in enumerate(confs):
        rows = {k: v[j * n:(j + 1) * n] for k, v in off.items()}
        w = {k: sum(r["wall"] for r in v) / n for k, v in rows.items()}
        for k in tot:
            tot[k] += w[k]
        err = np.array([r["error"] for r in rows["baseline"]])
        scatter = float(np.sqrt(np.mean(err ** 2)))
        diff = max(float(np.max(np.abs(np.subtract(a["x"], b["x"]))))
                   for a, b in zip(rows["new"], rows["baseline"]))
        print(f"    {name:24s} new {w['new']:6.2f} s  baseline {w['baseline']:6.2f} s  "
              f"({w['baseline'] / w['new']:5.1f}x); max |x_new - x_baseline| {diff:.2e} m = "
              f"{diff / scatter:.1e} of the RMS error {scatter:.2e} m")
    print(f"    per fit, mean over the configurations: new {tot['new'] / len(confs):.2f} s, "
          f"baseline {tot['baseline'] / len(confs):.2f} s ({tot['baseline'] / tot['new']:.1f}x)"
          f"; {_load()}")


if __name__ == "__main__":
    if len(sys.argv) == 3 and sys.argv[1] == "--worker":
        worker(sys.argv[2])
    else:
        main()
