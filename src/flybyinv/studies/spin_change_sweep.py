"""How the 2029 encounter changes Apophis's tumbling spin, over what is not known of the state.

For each published spin set (Pravec et al. 2014, Lee et al. 2022) draw ``--draws`` SAM states
with phases uniform in time along the free motion and (unless ``--phases-only``) the published
uncertainties, start them ``--start-offset`` s before the 2029-04-13 13:30 TDB JPL state (moved
back with the full force model), fly them through the encounter with Earth J2, Moon and Sun in
orbit and degree-2 torque (six-point body with the drawn ratios), and compare the osculating
spin states before and 32-40 h after perigee, mode by mode. Prints the fractions that stay SAM
or go to LAM (binomial sigma), the period ratios of the draws that stayed SAM, the LAM periods
of those that changed, and the pole shift (medians with their sampling sigma).

The logic lives in :mod:`flybyinv.studies.spin_change` (also run by ``flybyinv study``)::

    python -m flybyinv.studies.spin_change_sweep --draws 1000 --seed 2029
"""

from __future__ import annotations

import argparse
import time

from .spin_change import START_OFFSET, spin_change_sweep


def _line(s: dict, unit: str = "") -> str:
    if not s.get("n"):
        return "none"
    sig = "" if s["median_sigma"] is None else f" +- {s['median_sigma']:.3g}"
    return (f"median {s['median']:.3g}{sig}{unit}, 5-95 % {s['p05']:.3g}..{s['p95']:.3g}, "
            f"range {s['min']:.3g}..{s['max']:.3g} ({s['n']} draws)")


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--draws", type=int, default=1000)
    ap.add_argument("--seed", type=int, default=2029)
    ap.add_argument("--start-offset", type=float, default=START_OFFSET)
    ap.add_argument("--phases-only", action="store_true",
                    help="published values, phases only (no parameter uncertainties)")
    args = ap.parse_args(argv)
    t0 = time.perf_counter()
    res = spin_change_sweep(args.draws, args.seed, uncertainties=not args.phases_only,
                            start_offset=args.start_offset, progress=True)
    for name, r in res.items():
        print(f"{name}: {r['draws']} draws, seed {r['seed']}, start {r['start']['epoch_tdb']} TDB,"
              f" sampled: {', '.join(r['sampled']) or 'phases only'}; model {r['model']}")
        for key, b in r["modes"].items():
            print(f"  {key}: {b['count']}/{b['n']} = {b['fraction']:.3f} +- {b['sigma']:.3f}")
        for q in ("p_phi_ratio", "p_psi_ratio"):
            print(f"  SAM->SAM {q}: {_line(r['same_mode'].get('SAM', {}).get(q, {}))}")
        for key, c in r["mode_changed"].items():
            print(f"  {key} P_phi: {_line(c['p_phi_after_h'], ' h')}")
            print(f"  {key} P_psi: {_line(c['p_psi_after_h'], ' h')}")
        print(f"  pole shift: {_line(r['all_draws']['pole_shift_deg'], ' deg')}")
        print(f"  E/E0 change: {_line(r['all_draws']['energy_ratio_change'])}")
    print(f"{time.perf_counter() - t0:.0f} s")


if __name__ == "__main__":
    main()
