"""Direct-sum gravity: compiled kernel vs a straightforward numpy sum, same run (issue 2).

Prints the speed-up, point evaluations per second and their fraction of the machine's
divide/square-root-bound ceiling (~1e9 per second on two cores), then the cost of the paper's
flyby (1e5 s, RK4 at 5 s) with the direct sum.

    python bench/bench_gravity.py [--points 20000]
"""

from __future__ import annotations

import argparse
import time

import numba
import numpy as np
from _common import best_time, ellipsoid_body, paper_initial

from flybyinv import GM_EARTH
from flybyinv.core.dynamics.gravity import force_torque_direct_sum, force_torque_direct_sum_numpy
from flybyinv.core.rotation import quat_to_matrix
from flybyinv.dynamics import RK4, DirectSumGravity, propagate

CEILING = 1e9  # point evaluations / s bound by one sqrt + one divide per point on 2 cores


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--points", type=int, default=20_000)
    args = ap.parse_args()
    body = ellipsoid_body(args.points)
    n = body.n_points
    d = np.ascontiguousarray(body.points_about_com)
    m = np.ascontiguousarray(body.masses)
    S0 = m @ d
    q = np.array([0.9, 0.1, -0.3, 0.2]) / np.linalg.norm([0.9, 0.1, -0.3, 0.2])
    R = quat_to_matrix(q)
    r_n = np.array([3.0e7, 2.0e7, -1.0e7])
    r_b = R.T @ r_n

    t_np = best_time(lambda: force_torque_direct_sum_numpy(r_n, R, d, m, GM_EARTH), 5, 5)
    dT = np.ascontiguousarray(d.T)  # the kernel takes coordinate rows (3, n)
    t_nb = best_time(lambda: force_torque_direct_sum(r_b, dT, m, S0, body.total_mass, GM_EARTH),
                     7, 200)
    rate = n / t_nb
    print(f"direct sum, {n} points, {numba.get_num_threads()} threads")
    print(f"  numpy (straightforward)  {t_np * 1e6:9.1f} us/eval")
    print(f"  flybyinv kernel          {t_nb * 1e6:9.1f} us/eval")
    print(f"  speed-up vs numpy        {t_np / t_nb:9.1f} x   (target >= 10x)")
    print(f"  point-evaluations / s    {rate:9.3g}   = {rate / CEILING:.2f} of the ~1e9/s ceiling "
          "(target >= 0.5)")

    ini = paper_initial()
    propagate(body, ini, 100.0, gravity=DirectSumGravity())  # compile / load cache
    t0 = time.perf_counter()
    propagate(body, ini, 1e5, gravity=DirectSumGravity(), integrator=RK4(5.0))
    wall = time.perf_counter() - t0
    print(f"  paper flyby, 1e5 s RK4 at 5 s (80,000 force+torque evaluations): {wall:.2f} s")


if __name__ == "__main__":
    main()
