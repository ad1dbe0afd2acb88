"""``flybyinv study``: the 2029 Apophis study (spin change, inversion accuracy, force model)."""

from __future__ import annotations


def run_change(args) -> int:
    """``flybyinv study change``: the detection map of a change in the mass distribution."""
    from ..report.change import write_change_report
    from ..studies.change_study import run_change_study

    r = run_change_study(args.out, draws=200 if args.draws is None else args.draws,
                         seed=args.seed, quick=args.quick, progress=not args.quiet)
    write_change_report(r, args.out)
    for row in r["map"]["rows"]:
        if row["noise_factor"] == 1.0:
            print(f"t_c = perigee + {row['t_c_after_perigee_h']:g} h: slide of "
                  f"{row['slide_mass_5sigma_kg']:.3g} kg at 5 sigma (dI), "
                  f"{row['slide_mass_from_dc_5sigma_kg']:.3g} kg (dc)")
    n = r["monte_carlo"]["null"]
    print(f"no change, {n['draws']} draws: false alarms at 5 % "
          f"{n['false_alarm']['0.05']['rate']:.3f} +- {n['false_alarm']['0.05']['sigma']:.3f}")
    print(f"wrote {args.out}/change.json, change.md, change_map.png/.pdf "
          f"({r['wall_time_s']:.0f} s)")
    return 0


def run(args) -> int:
    if args.scenario == "change":
        return run_change(args)
    if args.draws is None:
        args.draws = 1000
    from ..report.study2029 import spin_runs, write_report
    from ..studies.study2029 import run_study

    r = run_study(args.scenario, args.out, draws=args.draws, seed=args.seed, quick=args.quick,
                  batch=not args.no_batch, calibrate=args.calibrate, progress=not args.quiet)
    write_report(r, args.out)
    spin = r["spin_change"]
    for label, s in spin_runs(spin).items():
        ratio = s["same_mode"].get("SAM", {}).get("p_phi_ratio", {})
        lam = s["modes"].get("SAM->LAM", {"fraction": 0.0, "sigma": 0.0})
        span = (f"P_phi x{ratio['p05']:.2f}-{ratio['p95']:.2f} (5-95 %, the "
                f"{ratio['n']} that stayed SAM)" if ratio.get("n") else "none stayed SAM")
        print(f"{label}, {s['draws']} draws: SAM->LAM {lam['fraction']:.3f} +- "
              f"{lam['sigma']:.3f}; {span}; pole shift median "
              f"{s['all_draws']['pole_shift_deg']['median']:.1f} deg")
    chk = spin["start_time_check"]
    print(f"start-time check ({chk['start_offsets_s'][0] / 3600:.0f} h vs "
          f"{chk['start_offsets_s'][1] / 3600:.0f} h): largest |z| {chk['max_abs_z']:.2f}")
    inv = r["inversion"]
    for arc, res in inv["offset"].items():
        m = res["matched"]
        worst = {k: max(abs(x) for x in e["bias_sigma"]) for k, e in res.items() if k != "matched"}
        print(f"offset, arc {arc}: error {[round(x, 3) for x in m['error_m']]} m, sigma "
              f"{[round(x, 3) for x in m['sigma_m']]} m; bias when omitted (sigma): "
              + ", ".join(f"{k} {v:.3g}" for k, v in worst.items()))
    if "skipped" not in inv["inertia"]:
        print("ratio sigma after/before the lunar pass: "
              f"{[round(x, 3) for x in inv['inertia']['sigma_ratio_after_over_before']]}")
    for k, e in inv["offset"]["after"].items():
        if e["warnings"]:
            print(f"  {k}: {', '.join(e['warnings'])} (status {e['status']})")
    print(f"wrote {args.out}/study.json, report.md, figures ({r['wall_time_s']:.0f} s)")
    return 0


def configure(sub) -> None:
    s = sub.add_parser("study", help="the 2029 study: spin change over the unknown phases, "
                       "inversion accuracy with tracking passes, force-model departures")
    s.add_argument("scenario", nargs="?", default="apophis-2029",
                   help="real-date scenario (default apophis-2029; Goldstone passes are added "
                   "when it has no [tracking]); 'change': the detection map of a change in "
                   "the mass distribution (issue 20)")
    s.add_argument("--out", required=True, help="output folder")
    s.add_argument("--draws", type=int, default=None,
                   help="spin states per set and sweep (default 1000; --quick: 6); 'change': "
                   "no-change Monte Carlo draws (default 200)")
    s.add_argument("--seed", type=int, default=2029, help="seed of the phases and noise")
    s.add_argument("--quick", action="store_true", help="small sizes, no batch fits (seconds)")
    s.add_argument("--calibrate", type=int, default=0, metavar="N",
                   help="re-observe N times to check the formal sigmas (>= 50 for a claim)")
    s.add_argument("--no-batch", action="store_true", help="skip the batch attitude fits")
    s.add_argument("--quiet", action="store_true", help="no progress bars")
    s.set_defaults(func=run)
