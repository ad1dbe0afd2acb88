"""Did the flyby change Apophis? The detection map of a change in the mass distribution
(issue 20; ``flybyinv study change``).

For the 2029 Goldstone plan (the ``apophis-2029-goldstone`` scenario's passes: radar position
and velocity, radar-imaging attitude and angular velocity) the smallest change detectable at
5 sigma as a function of the time of the change ``t_c`` and of the noise, from the Cramér–Rao
bound of the change fit (:func:`flybyinv.invert.inertia.change_bound.change_bound`: Fisher
information of ``dI/Ixx`` with the attitude, spin and ratios marginalised, the orbit known), in
physical units:

* ``dI/Ixx`` per component (5 sigma, the other five change components marginalised too);
* the mass (kg) of a slide of stated geometry (:func:`slide_geometry`: 100 m downslope on the
  surface, from the long end toward the waist) -- directed 5 sigma, and the omnibus threshold
  (unknown change, 6-dof LR at the 5-sigma false-alarm level, 90 % power);
* ``|dc|`` (m) from the radar track (:func:`offset_change_bound`: the reference point's jump
  ``-R dc`` in position and velocity, orbit and offset marginalised), and the slide mass it
  means (``m = M |dc| / |d|``).

A small Monte Carlo confirms the bound on the same plan (:func:`monte_carlo`): the LR's
false-alarm rate at nominal levels without a change, and detection of a slide at the map's
directed 5-sigma mass. Noise scales with ``k`` (attitude and angular velocity together).
"""

from __future__ import annotations

import math
import time
import warnings
from dataclasses import replace

import numpy as np
from scipy import stats
from scipy.spatial.transform import Rotation

from ..dynamics import DOP853, MassMomentGravity
from ..dynamics.mass_change import MassChange, propagate_with_change, reference_shift
from ..invert.common.wls import skew
from ..invert.inertia.change import CHANGE_NAMES, P5_TWO_SIDED, fit_change
from ..invert.inertia.change_bayes import PRIOR_SIGMA, PRIOR_SIGMAS
from ..invert.inertia.change_bound import change_bound
from ..invert.orbit import orbit_stm
from ..scenarios import load_scenario, simulate
from ..scenarios.mass_change import mass_change_of, rigid
from ..scenarios.simulate import initial_state, observe_tracking, perturbations_of

T_C_HOURS = (1.0, 1.5, 2.0, 3.0, 4.0, 8.0, 16.0, 24.0)
"""Times of the change after perigee (h) on the map (the first Goldstone pass starts 0.5 h
after perigee: no data before perigee, so an earlier change has no 'before')."""
T_C_HOURS_RAMSES = (-6.0, -3.0, -1.0, 0.0, 1.0, 2.0, 4.0, 8.0, 16.0, 24.0)
"""The ground + Ramses map's times (:mod:`.change_ramses`): Ramses sees the body before
perigee, so a change at or before it is testable there."""
NOISE_FACTORS = (0.1, 1.0, 10.0, 100.0, 1000.0)
"""Noise of the attitude and angular velocity relative to the scenario's (paper baseline)."""
SLIDE_DISPLACEMENT_M = 100.0


class Case:
    """The Goldstone plan's truth: trajectory, body, tracks, orbit and spin at the first sample."""

    def __init__(self, scenario="apophis-2029-goldstone"):
        self.scenario = load_scenario(scenario) if isinstance(scenario, str) else scenario
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            self.sim = simulate(rigid(self.scenario))   # the rigid truth (no [mass_change])
        self.body, self.traj = self.sim.body, self.sim.trajectory
        self.gm = float(self.scenario.orbit["gm"])
        self.pert = perturbations_of(self.scenario)
        self.t_perigee = float(self.sim.perigee()["time_s"])   # truth.json's, one source
        att = self.sim.tracks["attitude"]
        self.att = self._truth_values(att)
        self.radar = self.sim.tracks["radar"]
        i0 = self._index(att.t[:1])[0]
        self.orbit = {"r0": np.array(self.traj.r_c[i0]), "v0": np.array(self.traj.v_c[i0]),
                      "t0": float(att.t[0])}
        self.x11 = np.r_[np.zeros(3), self.traj.omega[i0], self.body.normalised_ratios]

    def _index(self, t):
        idx = np.searchsorted(self.traj.t, np.asarray(t) - 1e-6)
        assert np.allclose(np.asarray(self.traj.t)[idx], t, atol=1e-6)
        return idx

    def _truth_values(self, obs):
        idx = self._index(obs.t)
        return replace(obs, q=np.array(self.traj.q[idx]), omega=np.array(self.traj.omega[idx]))


def slide_geometry(body, semi_axes, displacement=SLIDE_DISPLACEMENT_M):
    """A surface slide on the ellipsoid: the start at the surface point along (1, 1, 1) (B),
    displaced ``displacement`` m along the surface tangent toward the waist (-x projected on the
    tangent plane). Returns ``(start (3,), d (3,))`` in m, B (relative to the reference point,
    the centre of the ellipsoid)."""
    a = np.asarray(semi_axes, dtype=float)
    u = np.ones(3) / math.sqrt(3.0)
    p = u / math.sqrt(float(np.sum(u ** 2 / a ** 2)))
    n = p / a ** 2
    n /= np.linalg.norm(n)
    t = -np.eye(3)[0] + n[0] * n
    t /= np.linalg.norm(t)
    return p, displacement * t


def slide_direction(body, start, d, t_c=0.0, probe_mass=1.0e6):
    """``dN`` per kg of the slide (6,), by a probe mass (the change is linear in the mass to
    ``probe_mass / M`` ~ 2e-5 relative)."""
    ch = MassChange.slide(body, t_c, probe_mass, start, d)
    return ch.relative(body) / probe_mass


def offset_change_bound(radar, traj, t_c, gm, *, k=1.0):
    """Cramér–Rao bound of ``dc`` (m, B) from reference-point positions and velocities.

    Model ``r_o = r_c(t; x0) - R (c + H(t - t_c) dc)``, ``v_o = v_c - R (omega × (c + H dc))``
    with unknowns ``[r0, v0 (6), c (3), dc (3)]``, the attitude known, the Kepler
    state-transition matrix for the orbit's columns; sigmas the track's (times ``k``).
    Returns the (3, 3) covariance of ``dc``."""
    t = np.asarray(radar.t, dtype=float)
    idx = np.searchsorted(traj.t, t - 1e-6)
    r0, v0 = np.array(traj.r_c[idx[0]]), np.array(traj.v_c[idx[0]])
    _, _, Phi = orbit_stm(r0, v0, t - t[0], gm, central=True)
    R = Rotation.from_quat(np.asarray(traj.q)[idx][:, [1, 2, 3, 0]]).as_matrix()  # scalar last
    W = skew(np.asarray(traj.omega)[idx])
    H = (t >= t_c).astype(float)[:, None, None]
    n = t.size
    Jr = np.concatenate([Phi[:, 0:3, :], -R, -R * H], axis=2)
    RW = np.einsum("kij,kjl->kil", R, W)
    Jv = np.concatenate([Phi[:, 3:6, :], -RW, -RW * H], axis=2)
    Jr = Jr / (k * np.asarray(radar.sigma_r))[:, :, None]
    Jv = Jv / (k * np.asarray(radar.sigma_v))[:, :, None]
    J = np.concatenate([Jr, Jv], axis=1).reshape(6 * n, 12)
    s = np.linalg.norm(J, axis=0)
    C = np.linalg.pinv((J / s).T @ (J / s), rcond=1e-14) / np.outer(s, s)
    return C[9:12, 9:12]


def detection_map(case, *, t_c_hours=T_C_HOURS, noise_factors=NOISE_FACTORS, progress=True):
    """The map (module docstring) as a JSON-ready dict."""
    body = case.body
    M = float(body.total_mass)
    start, d = slide_geometry(body, case.scenario.body["semi_axes"])
    rows = []
    for h in t_c_hours:
        t_c = case.t_perigee + 3600.0 * h
        if t_c >= case.att.t[-2]:
            continue
        g = slide_direction(body, start, d, t_c)
        b = change_bound(case.att, gm=case.gm, t_c=t_c, truth=case.x11, orbit=case.orbit,
                         perturbations=case.pert)
        d_hat = d / np.linalg.norm(d)
        for k in noise_factors:
            C = b.change_covariance(k, k)
            sig = np.sqrt(np.clip(np.diag(C), 0, None))
            s_m = b.directed_sigma(g, k, k)
            m_omni = b.omnibus_threshold(g, p=P5_TWO_SIDED, power=0.9, k_att=k, k_omega=k)
            Cc = offset_change_bound(case.radar, case.traj, t_c, case.gm, k=k)
            s_dc_dir = 1.0 / math.sqrt(float(d_hat @ np.linalg.pinv(Cc) @ d_hat))
            rows.append({
                "t_c_after_perigee_h": h, "t_c_s": t_c, "noise_factor": k,
                "dI_over_Ixx_5sigma": dict(zip(CHANGE_NAMES, (5 * sig).tolist())),
                "slide_mass_5sigma_kg": 5 * s_m,
                "slide_mass_omnibus_kg": m_omni,
                "slide_dI_over_Ixx_5sigma": (5 * s_m * g).tolist(),
                "dc_5sigma_m": (5 * np.sqrt(np.diag(Cc))).tolist(),
                "dc_along_slide_5sigma_m": 5 * s_dc_dir,
                "slide_mass_from_dc_5sigma_kg": 5 * s_dc_dir * M / float(np.linalg.norm(d)),
            })
        if progress:
            r = [x for x in rows if x["t_c_after_perigee_h"] == h and x["noise_factor"] == 1.0]
            if r:
                print(f"  t_c = perigee + {h:g} h: slide 5-sigma {r[0]['slide_mass_5sigma_kg']:.3g}"
                      f" kg (dI), {r[0]['slide_mass_from_dc_5sigma_kg']:.3g} kg (dc)",
                      flush=True)
    return {"slide": {"start_m": start.tolist(), "displacement_m": d.tolist(),
                      "dN_per_kg": slide_direction(body, start, d).tolist()},
            "total_mass_kg": M, "Ixx_kg_m2": float(body.inertia_tensor[0, 0]),
            "t_perigee_s": case.t_perigee, "attitude_samples": int(case.att.t.size),
            "radar_samples": int(case.radar.t.size),
            "passes_s": case.att.meta.get("segments"), "rows": rows}


def _changed_trajectory(case, change):
    p = case.scenario.propagation
    return propagate_with_change(case.body, initial_state(case.scenario, case.body),
                                 p["duration"], change, gravity=MassMomentGravity(p["degree"]),
                                 translation=p["translation"],
                                 integrator=DOP853(rtol=p["rtol"]),
                                 output_step=p["output_step"], gm=case.gm,
                                 perturbations=case.pert)


def monte_carlo(case, *, t_c_hours=1.0, draws_null=200, draws_change=50, seed=2029,
                progress=True):
    """LR false-alarm rates without a change and detection of the map's 5-sigma slide."""
    t_c = case.t_perigee + 3600.0 * t_c_hours
    start, d = slide_geometry(case.body, case.scenario.body["semi_axes"])
    g = slide_direction(case.body, start, d, t_c)
    b = change_bound(case.att, gm=case.gm, t_c=t_c, truth=case.x11, orbit=case.orbit,
                     perturbations=case.pert)
    m5 = 5.0 * b.directed_sigma(g)
    change = MassChange.slide(case.body, t_c, m5, start, d)
    trajs = {"null": case.traj, "slide": reference_shift(_changed_trajectory(case, change),
                                                         change)}
    out = {"t_c_s": t_c, "t_c_after_perigee_h": t_c_hours, "slide_mass_kg": m5, "seed": seed}
    ss = np.random.SeedSequence(seed)
    for label, n in (("null", draws_null), ("slide", draws_change)):
        lr, z, lnb, t0 = [], [], [], time.perf_counter()
        for i, child in enumerate(ss.spawn(n)):
            rng = np.random.default_rng(child)
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                tr = observe_tracking(case.scenario, trajs[label], case.body.com_offset, {},
                                      rng=rng)["attitude"]
                f = fit_change(tr, gm=case.gm, t_c=t_c, orbit=case.orbit,
                               perturbations=case.pert, start=case.x11[6:11])
            lr.append(f.lr)
            z.append(f.directed(g)["z"])
            lnb.append([f.bayes_factor(tau)["ln_B10"] for tau in PRIOR_SIGMAS])
            if progress and (i + 1) % 10 == 0:
                print(f"  {label}: {i + 1}/{n} draws ({time.perf_counter() - t0:.0f} s)",
                      flush=True)
        lr, z = np.array(lr), np.array(z)
        lnb = np.array(lnb)
        rec = {"draws": n, "lr": lr.tolist(), "z": z.tolist(), "lr_mean": float(lr.mean()),
               "z_mean": float(z.mean()), "z_std": float(z.std(ddof=1)),
               "bayes_factor": _bayes_summary(lnb)}
        if label == "null":
            rec["false_alarm"] = {}
            for alpha in (0.1, 0.05, 0.01):
                k = int(np.sum(lr > stats.chi2.isf(alpha, 6)))
                rec["false_alarm"][str(alpha)] = {
                    "rate": k / n, "sigma": math.sqrt(alpha * (1 - alpha) / n)}
            rec["ks_pvalue_chi2_6"] = float(stats.kstest(lr, stats.chi2(6).cdf).pvalue)
        else:
            rec["detected_z_gt_3"] = float(np.mean(z > 3.0))
            rec["detected_lr_p_1e-3"] = float(np.mean(lr > stats.chi2.isf(1e-3, 6)))
        out[label] = rec
    return out


def _bayes_summary(lnb):
    """Per prior width ``tau``: the draws' ``ln B10`` ("change" over "no change"; Laplace =
    Savage–Dickey, :mod:`flybyinv.invert.inertia.change_bayes`), median, and the fractions
    with ``B10 > 1`` and ``B10 > 100`` (Jeffreys' "decisive") with their binomial sigma."""
    n = lnb.shape[0]
    out = {"prior_sigmas": list(PRIOR_SIGMAS), "default_prior_sigma": PRIOR_SIGMA,
           "ln_B10": lnb.tolist(), "by_prior": {}}
    for j, tau in enumerate(PRIOR_SIGMAS):
        col = lnb[:, j]
        rec = {"median_ln_B10": float(np.median(col))}
        for label, cut in (("B10_gt_1", 0.0), ("B10_gt_100", math.log(100.0))):
            p = float(np.mean(col > cut))
            rec[label] = {"fraction": p, "sigma": math.sqrt(max(p * (1 - p), 1.0 / n) / n)}
        out["by_prior"][f"{tau:g}"] = rec
    return out


def simulate_with_change(scenario="apophis-2029-slide", seed=None):
    """The scenario flown through its ``[mass_change]``: ``(case, change, tracks)`` with the
    tracking plan observed (seed: the scenario's unless given)."""
    case = Case(scenario)
    change = mass_change_of(case.scenario, case.body, case.t_perigee)
    if change is None:
        raise ValueError(f"scenario {case.scenario.name!r} has no [mass_change]")
    traj = reference_shift(_changed_trajectory(case, change), change)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        tracks = observe_tracking(case.scenario, traj, case.body.com_offset, {}, rng=seed)
    return case, change, tracks
