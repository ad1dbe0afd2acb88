"""``flybyinv plan``: the 2029 observing plan in instrument units (issue 17, item 8)."""

from __future__ import annotations


def run(args) -> int:
    import json
    from pathlib import Path

    from .._values import json_default, write_text_atomic
    from ..scenarios import load_scenario, simulate
    from ..studies.plan2029 import markdown, plan_study

    step = float(args.output_step)
    scenario = load_scenario(args.scenario).replace(
        propagation={"output_step": step}, observation={"cadence": step, "noise": "none"})
    sim = simulate(scenario)
    result = plan_study(sim, cadence=args.bound_cadence, target_offset_m=args.target_offset,
                        target_ratio=args.target_ratio, target_moments3_m=args.target_moments3)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    write_text_atomic(out / "plan.json", json.dumps(result, indent=1, default=json_default))
    text = markdown(result)
    write_text_atomic(out / "plan.md", f"# {scenario.name}: what each instrument gives\n\n"
                      "Cramér–Rao bound of the joint estimate (attitude, ratios, degree-3 "
                      "moments, orbit, offset) on the scenario's noise-free measurements at "
                      "their stated sigmas (flybyinv.studies.plan2029).\n\n" + text)
    print(text, end="")
    print(f"wrote {out}/plan.json, plan.md ({result['wall_time_s']:.0f} s)")
    return 0


def configure(sub) -> None:
    s = sub.add_parser("plan", help="the 2029 observing plan: sigma of the offset, ratios and "
                       "degree-3 moments per combination of instruments, and the accuracy each "
                       "instrument needs (µs, Hz, arcsec, mag, px)")
    s.add_argument("scenario", nargs="?", default="apophis-2029-plan",
                   help="real-date scenario with [[tracking.measurement]] tables (default "
                   "apophis-2029-plan)")
    s.add_argument("--out", required=True, help="output folder (plan.json, plan.md)")
    s.add_argument("--output-step", type=float, default=60.0,
                   help="trajectory output step (s) of the simulated truth (default 60; the "
                   "tracks' cadences must be multiples of it)")
    s.add_argument("--bound-cadence", type=float, default=3600.0,
                   help="cadence (s) of the bound's carrier samples, which hold no data")
    s.add_argument("--target-offset", type=float, default=5.0, help="m (default 5)")
    s.add_argument("--target-ratio", type=float, default=1e-3, help="(default 1e-3)")
    s.add_argument("--target-moments3", type=float, default=10.0, help="m (default 10)")
    s.set_defaults(func=run)
