"""``flybyinv invert`` on instrument files (issue 17, item 6): ADES PSV (radar delay/Doppler,
optical astrometry), lightcurve and landmark-image ECSV, besides state-table ECSV.

Routing (each quantity from the data that determine it, or a one-line refusal, exit 2):

* **offset**: the joint orbit + offset fit
  (:func:`~flybyinv.invert.offset.joint_measured.joint_measured`) on every position-information
  kind (radar delay, radar Doppler, optical astrometry) and the state tracks that record
  positions; the attitude at every sample from the state tracks that record attitude and
  angular velocity (never interpolated); the a-priori orbit from ``--apriori-orbit``
  (an SPK kernel, :func:`~flybyinv.observe.measurements.spk.read_spk`) or, without it, the state
  track's position/velocity sample nearest the first datum, Kepler-stepped to it;
* **inertia**: the batch attitude fit on photometry and/or imaging
  (:func:`~flybyinv.invert.inertia.batch_measured.batch_measured`; with the state attitude
  samples besides, when given) along the offset fit's orbit; without them the existing batch on
  the state tracks (``--method``) when they record positions, else the batch fit of the attitude
  samples alone along the measured orbit (``batch_measured`` with no measurement values).
  Start: ``--spin-start FILE.json`` (``q0``, ``omega0`` at the first sample, ``ratios``), else
  the attitude samples' nearest the first sample and the ``--body``'s ratios.

Time base and force model: the state files' record (epoch, GM, frame, force model); without
state files the lightcurve/image files' record, else ``truth.json``'s trajectory record; an ADES
file is read on that epoch and GM (its own ``flybyinv`` comment, when present, must agree).
"""

from __future__ import annotations

import json
from dataclasses import replace
from pathlib import Path

import numpy as np

from ..errors import FlybyinvError
from ..invert.common.trust import STATUS_MODEL_REJECTED
from ..invert.inertia.batch_measured import BatchMeasuredOptions
from ..invert.offset.joint_measured import JointMeasuredOptions

POSITION_KINDS = ("radar_delay", "radar_doppler", "optical_astrometry")
ATTITUDE_KINDS = ("photometry", "landmark_imaging")


def _table_kind(path: Path) -> str:
    """``"ades"``, ``"photometry"``, ``"landmark_imaging"`` or ``"state"`` of an input file."""
    if path.suffix.lower() == ".psv":
        return "ades"
    if path.suffix.lower() == ".ecsv":
        try:
            with path.open() as fh:
                for _, line in zip(range(400), fh, strict=False):
                    if not line.startswith("#"):
                        break
                    if "flybyinv_table:" in line:  # "# - {flybyinv_table: photometry}"
                        kind = line.split("flybyinv_table:", 1)[1].strip().strip("}'\" ")
                        if kind in ATTITUDE_KINDS:
                            return kind
        except OSError as exc:
            raise FlybyinvError(f"{path}: cannot read ({exc.strerror or exc})") from None
    return "state"


def is_measured_input(paths, apriori=None) -> bool:
    """Whether ``flybyinv invert`` takes the measured path (any instrument file, or an
    ``--apriori-orbit``)."""
    return apriori is not None or any(_table_kind(Path(p)) != "state" for p in paths)


def _truth_record(spec: str):
    """``(truth dict or None, scenario or None)`` of a ``--body truth.json``."""
    if not spec.endswith(".json"):
        return None, None
    from ..scenarios import parse_scenario
    try:
        truth = json.loads(Path(spec).read_text())
        return truth, parse_scenario(truth["scenario"]["raw"], source=spec)
    except (OSError, KeyError, json.JSONDecodeError) as exc:
        raise FlybyinvError(f"--body {spec}: not a truth.json written by flybyinv simulate "
                            f"({exc})") from None


def _body(args, scen):
    """``(bounds MassModel, truth MassModel or None, shape)`` of ``--body``."""
    from ..body import build_body
    from ..scenarios import build_scenario_body, build_shape
    from ._shared import shape_from_arg

    if scen is not None:
        shape = build_shape(scen)
        body = build_scenario_body(scen, shape=shape)
        return body, body, shape
    shape = shape_from_arg(args.body, args.units)
    return build_body(shape, n_points=5000), None, shape


def _reference_model(states, attitude_values, truth):
    """The record every datum is put on (module docstring)."""
    if states is not None:
        return states.model
    if attitude_values:
        return attitude_values[0].model
    if truth is not None:
        from ..observe.model import ObservationModel
        meta = dict(truth.get("trajectory_meta") or {})
        meta.setdefault("epoch_tdb", truth.get("epoch_tdb"))
        try:
            return ObservationModel.from_trajectory_meta(meta)
        except (FlybyinvError, KeyError, TypeError, ValueError):
            return None
    return None


def _on_record(value, ref, path):
    """``value`` with the reference record's force model and frame; epoch and GM must agree."""
    for key in ("epoch", "gm"):
        if getattr(value.model, key) != getattr(ref, key):
            raise FlybyinvError(f"{path}: {value.kind} has {key} {getattr(value.model, key)!r}, "
                                f"the other files {getattr(ref, key)!r}: not of one run")
    return replace(value, model=replace(value.model, perturbations=ref.perturbations,
                                        frame=ref.frame))


def _window(edges, obs, flag):
    if not edges:
        return None
    if obs is not None:
        from ._shared import resolve_window
        return resolve_window(edges, obs, flag)[0]
    try:
        return (float(edges[0]), float(edges[1]))
    except ValueError:
        raise FlybyinvError(f"{flag}: without state files the window is in seconds past the "
                            f"epoch, got {edges!r}") from None


def _apriori(args, ref, states, t_first):
    """``(x0 (6,), source)`` at ``t_first``: the SPK kernel, else the state track."""
    if args.apriori_orbit:
        from ..observe.measurements.spk import read_spk
        try:
            orbit = read_spk(args.apriori_orbit, ref.epoch)
            r, v = orbit.state(np.array([t_first]))
        except Exception as exc:  # noqa: BLE001 - spiceypy raises its own types
            raise FlybyinvError(f"--apriori-orbit {args.apriori_orbit}: cannot read the SPK "
                                f"kernel at t = {t_first:.3f} s ({type(exc).__name__}: "
                                f"{str(exc).splitlines()[0] if str(exc) else ''})") from None
        return np.r_[r[0], v[0]], f"SPK {args.apriori_orbit}", orbit
    if states is not None and states.r_o is not None and states.v_o is not None:
        from ..invert.orbit import kepler_states
        ok = np.flatnonzero(np.all(np.isfinite(states.r_o), axis=1)
                            & np.all(np.isfinite(states.v_o), axis=1))
        if ok.size:
            k = ok[np.argmin(np.abs(states.t[ok] - t_first))]
            r, v = kepler_states(states.r_o[k], states.v_o[k],
                                 np.array([t_first - states.t[k]]), ref.gm)
            return np.r_[r[0], v[0]], f"state sample at t = {states.t[k]:.3f} s (Kepler)", None
    raise FlybyinvError("the measurements need an a-priori orbit: pass --apriori-orbit "
                        "trajectory.bsp (an SPK kernel) or a state file with positions and "
                        "velocities")


def _spin_start(args, attitude, t0, ratios):
    if args.spin_start:
        try:
            d = json.loads(Path(args.spin_start).read_text())
            return {"q0": d["q0"], "omega0": d["omega0"], "ratios": d["ratios"],
                    **({"u": d["u"]} if "u" in d else {})}, f"--spin-start {args.spin_start}"
        except (OSError, KeyError, TypeError, json.JSONDecodeError) as exc:
            raise FlybyinvError(f"--spin-start {args.spin_start}: a JSON object with q0 (4), "
                                f"omega0 (3) rad/s at the first sample and ratios (5) "
                                f"({type(exc).__name__}: {exc})") from None
    if attitude is None:
        raise FlybyinvError("the attitude fit on photometry/imaging needs a start: pass "
                            "--spin-start FILE.json (q0, omega0 at the first sample, ratios: a "
                            "lightcurve spin-state solution) or attitude observations")
    k = int(np.argmin(np.abs(attitude.t - t0)))
    if abs(attitude.t[k] - t0) > 1e-6:
        raise FlybyinvError(f"no attitude sample at the first measurement (t = {t0:.3f} s; the "
                            f"nearest is {abs(attitude.t[k] - t0):.3g} s away): pass "
                            "--spin-start FILE.json")
    return {"q0": attitude.q[k], "omega0": attitude.omega[k],
            "ratios": np.asarray(ratios, float)}, "attitude samples + --body ratios"


def _read_all(args, shape):
    """``(inputs record, states or None, ades values, attitude values)``."""
    from ..observe import read_observations
    from ..observe.measurements.ecsv import read_imaging, read_lightcurve
    from ..observe.merge import merge_tracks

    kinds = {str(p): _table_kind(Path(p)) for p in args.observations}
    state_paths = [p for p in args.observations if kinds[str(p)] == "state"]
    states = None
    if state_paths:
        tracks = [read_observations(p) for p in state_paths]
        states = merge_tracks(tracks, labels=[Path(p).name for p in state_paths])
    inputs, attitude_values = [], []
    for p in state_paths:
        inputs.append({"file": str(p), "format": "state ECSV/CSV", "kinds": None})
    for p in args.observations:
        if kinds[str(p)] == "photometry":
            v = read_lightcurve(p, shape=shape)
        elif kinds[str(p)] == "landmark_imaging":
            v = read_imaging(p)
        else:
            continue
        attitude_values.append((p, v))
    return kinds, states, attitude_values, inputs


def run_measured(args, inertia_options: dict, com_options: dict) -> tuple:
    """Read, route and fit (module docstring); ``(inertia, offset, record)``."""
    from ..observe.measurements.ades import read_ades

    truth_rec, scen = _truth_record(args.body)
    bounds_body, truth_body, shape = _body(args, scen)
    kinds, states, att_values, inputs = _read_all(args, shape)
    ref = _reference_model(states, [v for _, v in att_values], truth_rec)
    ades_paths = [p for p in args.observations if kinds[str(p)] == "ades"]
    if ref is None and ades_paths:
        ref = next(iter(read_ades(ades_paths[0]).values())).model
    if ref is None:
        raise FlybyinvError("no file gives the time base: give a state, lightcurve, image or "
                            "ADES file")
    if states is not None:
        inputs[:] = [{**i, "kinds": list(states.model.observables)} for i in inputs]
    values = []
    for p in ades_paths:
        got = read_ades(p, epoch=ref.epoch, gm=ref.gm)
        inputs.append({"file": str(p), "format": "ADES PSV",
                       "kinds": {k: int(v.t.size) for k, v in got.items()}})
        values += [_on_record(v, ref, p) for v in got.values()]
    for p, v in att_values:
        inputs.append({"file": str(p), "format": "ECSV", "kinds": {v.kind: int(v.t.size)}})
        values.append(_on_record(v, ref, p))
    window = _window(args.window, states, "--window")
    com_window = _window(args.com_window, states, "--com-window") or window
    states_in = states if states is None or window is None else states.window(*window)
    states_com = states if states is None or com_window is None else states.window(*com_window)
    pos_values = [v for v in values if v.kind in POSITION_KINDS]
    att_meas = [v for v in values if v.kind in ATTITUDE_KINDS]
    if com_window is not None:
        pos_values = [v.window(*com_window) for v in pos_values]
    if window is not None:
        att_meas = [v.window(*window) for v in att_meas]
    pos_values = [v for v in pos_values if v.t.size]
    att_meas = [v for v in att_meas if v.t.size]
    attitude = attitude_com = None
    if states is not None and states.model.observes("attitude") \
            and states.model.observes("angular_velocity"):
        attitude, attitude_com = states_in, states_com
    state_pos = states is not None and states.model.observes("position")
    given = sorted({v.kind for v in values} | (set(states.model.observables)
                                               if states is not None else set()))

    # what the mix determines (refuse before fitting anything)
    if not att_meas and attitude is None:
        raise FlybyinvError(f"the inputs ({', '.join(given)}) cannot determine the inertia: it "
                            "needs attitude information (lightcurves.ecsv, images.ecsv or "
                            "attitude observations); radar and astrometry see only the orbit")
    if not pos_values and not state_pos:
        raise FlybyinvError(f"the inputs ({', '.join(given)}) cannot determine the offset: it "
                            "needs position information (radar delay/Doppler, astrometry in "
                            "ADES PSV, or position observations)")
    if attitude_com is None:
        raise FlybyinvError("the offset fit needs the attitude at every measurement time: give "
                            "attitude observations on the same samples (e.g. "
                            "observations_attitude.ecsv)")
    if args.com_method not in (None, "joint"):
        raise FlybyinvError(f"--com-method {args.com_method!r}: instrument measurements are "
                            "fitted by the joint orbit + offset fit only (--com-method joint)")

    from ..invert.common.validate import com_bounds
    from ..invert.inertia.batch_measured import batch_measured
    from ..invert.offset.joint_measured import joint_measured

    box = com_bounds(bounds_body)
    data = list(pos_values)
    if state_pos:
        data.insert(0, states_com)
    t_first = min(float(np.min(d.t)) for d in data)
    x0, apriori_source, spk = _apriori(args, ref, states_com, t_first)
    if spk is not None:     # every row's stations see the a-priori orbit (ADES horizon check)
        for p in ades_paths:
            read_ades(p, epoch=ref.epoch, gm=ref.gm, apriori=spk)
    c_truth = None if truth_body is None else truth_body.com_offset
    com_opts = {k: v for k, v in com_options.items() if k != "gm"}
    com = joint_measured(data, attitude=attitude_com, bounds=box, x0=x0, truth=c_truth,
                         gm=com_options.get("gm"), options=JointMeasuredOptions.from_mapping(
                             com_opts, source="--com-option"))
    flown = "kepler" if ref.perturbations is None else "+".join(ref.perturbations.names)
    provenance = {"force_model": flown, "force_model_source": "data", "data_force_model": flown}
    com = replace(com, meta={**com.meta, "apriori_orbit": apriori_source, **provenance})

    ratios_truth = None if truth_body is None else truth_body.normalised_ratios
    dropped = 0
    if att_meas or not state_pos:
        # the orbit is the joint fit's, integrated forward from its first datum: the attitude
        # data before it are left out (counted in the record)
        t_orb = float(com.meta["epoch_s"])
        before = [int(np.count_nonzero(v.t < t_orb)) for v in att_meas]
        att_meas = [v.window(t_orb, 1e300) for v in att_meas]
        att_meas = [v for v in att_meas if v.t.size]
        if attitude is not None:
            before.append(int(np.count_nonzero(attitude.t < t_orb)))
            attitude = attitude.window(t_orb, float(attitude.t[-1]))
        dropped = sum(before)
        t_all = [np.asarray(v.t, float) for v in att_meas]
        if attitude is not None:
            t_all.append(np.asarray(attitude.t, float))
        t0 = float(np.min(np.concatenate(t_all)))
        start, start_source = _spin_start(args, attitude, t0, bounds_body.normalised_ratios)
        opts = BatchMeasuredOptions.from_mapping(
            {k: v for k, v in inertia_options.items() if k not in ("moments3", "gm")},
            source="--option")
        m3, gm_i = inertia_options.get("moments3", "auto"), inertia_options.get("gm")
        est = batch_measured(att_meas, orbit=com, start=start, attitude=attitude,
                             truth=ratios_truth, gm=gm_i,
                             options=opts.replace(moments3=m3 is True))
        if m3 == "auto":
            # degree 2 first; when its fit statistics reject the model (status -5: a torque
            # term missing) the degree-3 fit, kept if it is accepted (on the 11 h plan arc:
            # binned p 2e-27 at degree 2, status 1 and ratios within 1 sigma at degree 3)
            choice = {"rule": "auto: degree 2, degree 3 when degree 2 is rejected",
                      "degree2_status": est.status, "degree2_message": est.message}
            if est.status == STATUS_MODEL_REJECTED:
                est3 = batch_measured(att_meas, orbit=com, start=start, attitude=attitude,
                                      truth=ratios_truth, gm=gm_i,
                                      options=opts.replace(moments3=True))
                choice.update(degree3_status=est3.status, degree3_message=est3.message)
                if est3.status > 0:
                    est = est3
            est.meta["torque_degree_choice"] = choice
        est = replace(est, meta={**est.meta, "start_source": start_source, **provenance})
        inertia_route = ("batch_measured on " + " + ".join(
            [v.kind for v in att_meas] + (["attitude samples"] if attitude is not None
                                          else [])) + " along the joint_measured orbit")
    else:
        from ..invert import invert_inertia
        est = invert_inertia(states_in, method=args.method, truth=ratios_truth, rng=args.seed,
                             **inertia_options)
        inertia_route = f"{args.method} on the state tracks (its own orbit fit)"
    record = {"inputs": inputs, "kinds_given": given,
              "inertia": {"route": inertia_route, "kinds": est.meta.get("kinds")
                          or list(states.model.observables)},
              "com_offset": {"route": "joint_measured", "kinds": com.meta.get("kinds"),
                             "apriori_orbit": apriori_source},
              "time_base": {"epoch_tdb": ref.epoch, "gm": ref.gm, "frame": ref.frame,
                            "force_model": "kepler" if ref.perturbations is None
                            else "+".join(ref.perturbations.names)},
              "attitude_samples_before_orbit_epoch": dropped,
              "window_s": None if window is None else list(window),
              "com_window_s": None if com_window is None else list(com_window)}
    return est, com, record


_JOINT_OPTIONS = JointMeasuredOptions.names() + ("gm",)
"""--com-option keys: the joint fit's options, and ``gm`` (m^3/s^2; default the data's)."""
_BATCH_OPTIONS = BatchMeasuredOptions.names() + ("gm",)
"""--option keys: the measured batch fit's options (``moments3`` also "auto": degree 2, degree 3
when degree 2 is rejected), and ``gm``."""


def _only(options: dict, allowed, flag: str, who: str) -> dict:
    bad = sorted(set(options) - set(allowed))
    if bad:
        raise FlybyinvError(f"{flag} {bad[0]}: not an option of {who} (allowed: "
                            f"{', '.join(allowed)})")
    return dict(options)


def run(args) -> int:
    """The measured path of ``flybyinv invert`` (module docstring); the exit codes of
    :func:`flybyinv.cli.invert.run`."""
    import sys

    from . import _estimates as I
    from ._shared import parse_options

    inertia_options = _only({k: v for k, v in parse_options(args.option, "--option").items()},
                            _BATCH_OPTIONS, "--option", "the measured batch fit")
    com_options = _only(parse_options(args.com_option, "--com-option"), _JOINT_OPTIONS,
                        "--com-option", "joint_measured")
    if args.moments3 is not None:
        inertia_options.setdefault("moments3", {"on": True, "off": False,
                                                "auto": "auto"}[args.moments3])
    if args.method not in ("batch", None):
        raise FlybyinvError(f"--method {args.method!r}: with instrument files the inertia comes "
                            "from the batch fits (--method batch)")
    est, com, record = run_measured(args, inertia_options, com_options)
    estimates = (("inertia ratios", est), ("COM offset (m)", com))
    bound = [I._at_bound(e) for _, e in estimates]
    if any(I._untrusted_beyond_bound(e) for _, e in estimates):
        rc = I.EXIT_UNTRUSTED
    elif any(bound) and not args.allow_bound:
        rc = I.EXIT_AT_BOUND
    else:
        rc = 0
    if args.json:
        out = {}
        for fam, (_, e), b in zip(("inertia", "com_offset"), estimates, bound, strict=True):
            d = e.to_dict()
            d.pop("history_x", None)
            d.pop("history_f", None)
            for key in ("covariance_full", "covariance_noise_only", "consider_orbit", "x_full"):
                (d.get("meta") or {}).pop(key, None)
            d["sigma"] = None if e.covariance is None else \
                np.sqrt(np.clip(np.diag(e.covariance), 0, None)).tolist()
            d["labels"] = I._labels(e)
            d["at_bound"] = b
            d.update(I._trust(e))
            out[fam] = d
        out["body"] = I._body_record(args.body, args.units)
        out["run"] = {**record, "observations": list(args.observations),
                      "options": {"inertia": est.options.to_dict(),
                                  "com_offset": com.options.to_dict(),
                                  "given": {"inertia": inertia_options,
                                            "com_offset": com_options}},
                      "exit_code": rc}
        print(json.dumps(out, indent=2, default=str))
    else:
        for i in record["inputs"]:
            print(f"input {i['file']} ({i['format']}): {i['kinds']}")
        print(f"offset: {record['com_offset']['route']} on {record['com_offset']['kinds']}, "
              f"a-priori orbit {record['com_offset']['apriori_orbit']}")
        print(f"inertia: {record['inertia']['route']}")
        for title, e in estimates:
            I._print_table(title, e)
    if rc == I.EXIT_UNTRUSTED:
        why = "; ".join(f"{t}: {I._trust(e)['reason']}" for t, e in estimates
                        if not I._trust(e)["trusted"])
        print(f"flybyinv invert: not trusted ({why}); exit {I.EXIT_UNTRUSTED}", file=sys.stderr)
    elif rc == I.EXIT_AT_BOUND:
        print(f"flybyinv invert: exit {I.EXIT_AT_BOUND} (estimate at a bound)", file=sys.stderr)
    return rc
