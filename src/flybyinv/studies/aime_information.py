"""The information flybyinv adds on AIME's geometry (issue 18 item 4): one table of sigma.

AIME (Dinsmore & de Wit 2022) fits spin-only data -- the inertial spin vector every 2 minutes,
sigma_theta = 0.01 rad on its direction, sigma_P/P = 1e-7 on its rate -- with the initial spin
and the orbit known. flybyinv also fits the trajectory and attitude samples (attitude,
body-frame angular velocity, position, velocity; the paper's baseline noise 1e-4 rad and 1e-7
relative). On the same flight (``aime-reference-<case>``: same trajectory, same samples, same
truth) this module builds every Fisher matrix in **one** parameter space, the Cramer-Rao bound's
(:func:`flybyinv.invert.crb.cramer_rao_bound`: phi0, omega0, five inertia ratios, seven
observable degree-3 moments u, orbit r0 v0, offset), so the columns differ only in the data and
in which unknowns are free:

* ``spin_only_aime``: the spin-only Fisher matrix, AIME's unknowns (gamma0 = phi0_z -- a
  right rotation about body z at t0, the spin axis --, Iyy/Ixx, Izz/Ixx, u); all else known.
  This is AIME's Fisher width; it equals :func:`~flybyinv.invert.inertia.spin_sets.fit_spin`'s
  formal sigma (``spin_only_fit``, its own parameterisation and propagator) to ~1e-3 (tested);
* ``joint_aime``: spin-only + flybyinv's state data, the same unknowns (information adds:
  sigma <= ``spin_only_aime`` exactly);
* ``state_all_free``: flybyinv's state data alone, every unknown free (the bound as flybyinv
  fits it: the initial attitude and spin, products of inertia, orbit and offset estimated too);
* ``joint_all_free``: spin-only + state data, every unknown free (sigma <= ``state_all_free``).

sigma of K22, K20 and AIME's seven K3m from the ratios and u by the linear map of
:func:`flybyinv.invert.common.aime.aime_from_estimate` (K2 does not depend on the products of
inertia, nor K3 on them at K3m = 0, to first order). The spin-only rows: ``d ln|omega|/dp /
(sigma_P/P)`` and the two transverse components of ``d omega_N / |omega| / sigma_theta``
(AIME's ``theta^2 / sigma_theta^2``), ``d omega_N = R (d omega_B - [omega_B]x dphi)`` from the
attitude arc's variational equations (the orbit columns included: the torque depends on it).
"""

from __future__ import annotations

import numpy as np

from ..dynamics.attitude import rotation_matrices as quats_to_matrices  # public, not core/
from ..invert.attitude import AttitudeArc, right_jacobian
from ..invert.common import moments3 as M3
from ..invert.common.aime import _K3_PERM, AIME_K3_ORDER, aime_from_estimate
from ..invert.crb import _inverse, cramer_rao_bound
from ..observe import NoiseModel
from ..scenarios import load_scenario
from ..scenarios.simulate import build_scenario_body
from .aime import A_AIME, SIGMA_P_REL, SIGMA_THETA, aime_reference

K_NAMES = ("K22", "K20", *AIME_K3_ORDER)
COLUMNS = ("spin_only_fit", "spin_only_aime", "joint_aime", "state_all_free", "joint_all_free")
COLUMN_LABELS = {
    "spin_only_fit": "spin only, AIME's unknowns (fit_spin)",
    "spin_only_aime": "spin only, AIME's unknowns (bound's space)",
    "joint_aime": "spin + state data, AIME's unknowns",
    "state_all_free": "state data only, all unknowns free",
    "joint_all_free": "spin + state data, all unknowns free",
}


def _spin_information(body, traj, names, max_step, sigma_theta, sigma_p_rel):
    """Fisher matrix of AIME's spin-only data in the bound's parameter space ``names``."""
    t = np.asarray(traj.t, float)
    gm = float(traj.meta["gm"])
    r0, v0 = np.array(traj.r_c[0]), np.array(traj.v_c[0])
    q0, w0 = np.array(traj.q[0]), np.array(traj.omega[0])
    ratios = np.array(body.normalised_ratios)
    u = M3.observable_basis().T @ M3.normalised_moments3(body)
    p_att = 11 + u.size
    arc = AttitudeArc(t, (r0, v0, t[0]), gm, max_step=max_step, orbit_columns=True)
    Z0 = np.zeros((6, p_att + 6))
    Z0[0:3, 0:3] = right_jacobian(np.zeros(3))
    Z0[3:6, 3:6] = np.eye(3)
    q, w, Z = arc.propagate(q0, w0, ratios, u, Z0, sens=True, orbit=True)
    P = len(names)
    Zf = np.zeros((t.size, 6, P))
    Zf[:, :, :p_att + 6] = Z
    R = quats_to_matrices(np.ascontiguousarray(q))
    w = np.asarray(w, float)
    wx = np.zeros((t.size, 3, 3))
    wx[:, 0, 1], wx[:, 0, 2], wx[:, 1, 2] = -w[:, 2], w[:, 1], -w[:, 0]
    wx -= np.transpose(wx, (0, 2, 1))
    dwn = np.einsum("kij,kjp->kip", R, Zf[:, 3:6] - np.einsum("kij,kjp->kip", wx, Zf[:, 0:3]))
    wn = np.einsum("kij,kj->ki", R, w)
    rate = np.linalg.norm(wn, axis=1)
    s = wn / rate[:, None]
    e1 = np.cross(s, np.where(np.abs(s[:, :1]) < 0.9, [[1.0, 0, 0]], [[0, 1.0, 0]]))
    e1 /= np.linalg.norm(e1, axis=1, keepdims=True)
    e2 = np.cross(s, e1)
    rows = [np.einsum("ki,kip->kp", s, dwn) / (rate[:, None] * sigma_p_rel)]
    rows += [np.einsum("ki,kip->kp", e, dwn) / (rate[:, None] * sigma_theta) for e in (e1, e2)]
    J = np.concatenate(rows)
    return J.T @ J


def _k_sigma(cov, names, k_map):
    """sigma of K22, K20, AIME's K3m from a covariance over (a subset of) ``names``."""
    idx = [names.index(n) for n in (*k_map["ratio_names"], *k_map["u_names"])]
    Jk = k_map["J"]
    C = Jk @ cov[np.ix_(idx, idx)] @ Jk.T
    return dict(zip(K_NAMES, np.sqrt(np.clip(np.diag(C), 0, None)).tolist()))


def _k_map(body, names):
    """Linear map (ratios, u) -> (K22, K20, K3m in AIME's order) at the truth."""
    ratios = np.array(body.normalised_ratios)
    B3 = M3.observable_basis()
    m3 = B3 @ (B3.T @ M3.normalised_moments3(body))
    Jfull = aime_from_estimate(ratios, m3, A_AIME)["jacobian"]       # (12, 5 + 10)
    rows = [0, 2, *(5 + _K3_PERM)]
    ratio_names = names[6:11]
    u_names = tuple(n for n in names if n.startswith("u"))
    J = np.hstack([Jfull[rows, :5], Jfull[rows, 5:] @ B3])
    return {"J": J, "ratio_names": ratio_names, "u_names": u_names}


def information_table(case="asymmetric", *, case_run=None, noise=None, max_step=20.0,
                      spin_fit=None) -> dict:
    """The sigma of K22, K20, K3m on AIME's geometry, spin-only vs with flybyinv's data.

    Parameters
    ----------
    case : {"asymmetric", "symmetric"}
    case_run : dict, optional
        :func:`flybyinv.studies.aime.aime_case`'s flight (reused; default flown here).
    noise : NoiseModel or spec, optional
        Noise of the state data (attitude, angular velocity, position, velocity at every
        2-minute sample); default the paper's baseline.
    max_step : float
        RK4 step of the sensitivity propagation (s).
    spin_fit : dict, optional
        :func:`~flybyinv.studies.aime.aime_reference` report with ``parameters="aime"`` of the
        same case (reused for the ``spin_only_fit`` column).

    Returns
    -------
    dict: ``names`` (K22, K20, K3m), ``columns``, ``labels``, ``sigma`` {column: {name: sigma}},
    ``ratio_joint_to_spin`` (joint_aime / spin_only_aime), ``scenario``, ``n_samples``,
    ``window_s``, ``truth_K22_K20`` (from the body both use), ``noise``.
    """
    from .aime import aime_case

    run = case_run or aime_case(case)
    traj = run["trajectory"]
    body = build_scenario_body(load_scenario(run["scenario"]))
    law = NoiseModel.paper_baseline() if noise is None else noise
    crb = cramer_rao_bound((body, traj), noise=law, moments3=True, max_step=max_step)
    names = crb.names
    F_state = crb.information
    F_spin = _spin_information(body, traj, names, max_step, SIGMA_THETA, SIGMA_P_REL)
    k_map = _k_map(body, names)
    aime_idx = [names.index(n) for n in ("phi0_z", "Iyy/Ixx", "Izz/Ixx", *k_map["u_names"])]
    sub = list(aime_idx)

    def restricted(F):
        cov, _ = _inverse(F[np.ix_(sub, sub)])
        full = np.zeros((len(names), len(names)))
        full[np.ix_(sub, sub)] = cov
        return full

    sigma = {}
    cov_all_state, _ = _inverse(F_state)
    cov_all_joint, _ = _inverse(F_state + F_spin)
    sigma["spin_only_aime"] = _k_sigma(restricted(F_spin), names, k_map)
    sigma["joint_aime"] = _k_sigma(restricted(F_spin + F_state), names, k_map)
    sigma["state_all_free"] = _k_sigma(cov_all_state, names, k_map)
    sigma["joint_all_free"] = _k_sigma(cov_all_joint, names, k_map)
    rep = spin_fit or aime_reference(case, parameters="aime", case_run=run)
    sigma["spin_only_fit"] = {n: float(rep["formal_sigma"][n]) for n in K_NAMES}
    ratio = {n: sigma["joint_aime"][n] / sigma["spin_only_aime"][n] for n in K_NAMES}
    k2 = aime_from_estimate(np.array(body.normalised_ratios), None, A_AIME)["K"]
    return {"scenario": run["scenario"], "names": list(K_NAMES), "columns": list(COLUMNS),
            "labels": dict(COLUMN_LABELS), "sigma": {c: sigma[c] for c in COLUMNS},
            "ratio_joint_to_spin": ratio, "n_samples": int(np.asarray(traj.t).size),
            "window_s": [float(traj.t[0]), float(traj.t[-1])],
            "truth_K22_K20": [float(k2[0]), float(k2[2])],
            "truth_K22_K20_spin_fit": [rep["truth"]["K22"], rep["truth"]["K20"]],
            "noise": crb.meta["noise"], "spin_noise": {"sigma_theta_rad": SIGMA_THETA,
                                                       "sigma_p_rel": SIGMA_P_REL},
            "max_step_s": max_step}


def format_information(tab: dict) -> str:
    """Markdown table of :func:`information_table`."""
    cols = tab["columns"]
    n = tab["noise"]
    lines = [f"## Information flybyinv adds on AIME's geometry ({tab['scenario']})", "",
             (f"same flight, {tab['n_samples']} samples over {tab['window_s'][0]:.0f}-"
              f"{tab['window_s'][1]:.0f} s. Spin-only data: sigma_theta "
              f"{tab['spin_noise']['sigma_theta_rad']} rad, sigma_P/P "
              f"{tab['spin_noise']['sigma_p_rel']:g}. State data (flybyinv): attitude "
              f"{n['attitude']:g} rad, angular velocity / position / velocity {n['kind']} "
              f"{n['angular_velocity']:g} / {n['position']:g} / {n['velocity']:g}."), "",
             "| sigma | " + " | ".join(tab["labels"][c] for c in cols)
             + " | joint / spin (AIME's unknowns) |",
             "|---" * (len(cols) + 2) + "|"]
    for k in tab["names"]:
        lines.append(f"| {k} | " + " | ".join(f"{tab['sigma'][c][k]:.3e}" for c in cols)
                     + f" | {tab['ratio_joint_to_spin'][k]:.3g} |")
    return "\n".join(lines)
