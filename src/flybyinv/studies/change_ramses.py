"""The detection map of a change in the mass distribution for ground + Ramses (issue 20 item 3).

The ground plan is :mod:`flybyinv.studies.change`'s (the ``apophis-2029-goldstone`` passes:
radar-imaging attitude 1e-4 rad and angular velocity 1e-7 relative every 60 s on
[31620, 47160] s and [85500, 122400] s). Ramses is the ``apophis-2029-plan`` scenario's
companion (the same body, orbit, spin and propagation): station-keeping at a fixed offset
(8000, 4000, 3000) m (N, 9.4 km) from the reference point, its framing camera (150 mm, 14 µm,
1020 px: 93 µrad a pixel) on the body every 600 s through the scenario's 34 h, 100 surface
landmarks, those facing the camera, lit and in the field measured to 1 px (u, v), its own
relative position and camera attitude known (its navigation and star tracker). Each image
constrains the body's attitude at its time: the landmark-imaging partials
(:class:`~flybyinv.observe.measurements.imaging.LandmarkImagingModel`) whitened by the pixel
sigma give a 3x3 Fisher information ``F_k`` of the attitude error ``phi(t_k)`` (body frame,
the change fit's attitude residual), so the change fit's information gains
``sum_k Z_k^T F_k Z_k`` with ``Z_k = d phi(t_k)/dx`` the change problem's sensitivities
(:class:`~flybyinv.invert.inertia.change.ChangeProblem`, attitude rows). ESA's stated
Ramses requirement "spin state to 1 %" is not used as an input: what the images give is
computed from their geometry. What imaging does not give here: the centre-of-mass jump ``dc``
(the spacecraft's position is relative to the reference point, so a shift of the centre of
mass does not move the pixels in this model; Ramses' radio science would see it, not modelled).

The key difference from the ground plan: Ramses sees the body *before* perigee (from 8.3 h
before), so a change at or before perigee has a "before" and can be tested.
"""

from __future__ import annotations

import warnings

import numpy as np

from ..invert.attitude import AttitudeArc
from ..invert.inertia.change import CHANGE_NAMES, P5_TWO_SIDED, ChangeProblem, split_times
from ..invert.orbit_perturbed import perturbations_from
from .change import T_C_HOURS_RAMSES, slide_direction, slide_geometry

PLANS = ("ground", "ground + Ramses", "Ramses")


def ramses_imaging(case, scenario="apophis-2029-plan"):
    """The plan's landmark images of the truth (noise-free values, stated 1-px sigmas) on the
    ground case's trajectory: ``(t (m,), F (m, 3, 3), n_landmarks (m,), imaging)`` with
    ``F_k`` the attitude information of image ``k`` (rad^-2)."""
    from ..observe.measurements.base import ReferenceState, measurement_model
    from ..observe.measurements.simulate import observe_measurements, true_state
    from ..observe.tracking_config import measurement_tracks_from_dict
    from ..scenarios import load_scenario
    from ..scenarios.simulate import build_shape

    plan = load_scenario(scenario)
    for key in ("body", "orbit", "attitude", "propagation"):
        if getattr(plan, key) != getattr(case.scenario, key):
            raise ValueError(f"{scenario}'s [{key}] differs from {case.scenario.name}'s: the "
                             "images would not be of the same truth")
    track = [t for t in measurement_tracks_from_dict(plan.tracking) if t.kind == "imaging"]
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        m = observe_measurements(case.traj, case.body.com_offset, track, rng=0,
                                 draw_noise=False, shape=build_shape(plan))[track[0].name][0]
    k = np.asarray(m.meta["attitude_samples"])
    t = np.asarray(case.traj.t)[k]
    st, _, _ = true_state(case.traj, case.body.com_offset, k, t, case.gm)
    st = ReferenceState(t, st.r, st.v, np.asarray(case.traj.q)[k],
                        np.asarray(case.traj.omega)[k])
    A = measurement_model(m).partials(st)["phi"] / np.asarray(m.sigma_px,
                                                              dtype=float).reshape(-1, 1, 1)
    F_rows = np.einsum("kai,kaj->kij", A, A)
    times, inv = np.unique(t, return_inverse=True)
    F = np.zeros((times.size, 3, 3))
    np.add.at(F, inv, F_rows)
    return times, F, np.bincount(inv), m


class PlanInformation:
    """Sensitivities of the change problem on the union of the ground and Ramses times,
    started at the first of them (truth state there), for any ``t_c``."""

    def __init__(self, case, ramses_t, ramses_F, max_step=5.0):
        self.case = case
        g = case.att
        self.t = np.unique(np.r_[np.asarray(g.t, dtype=float), ramses_t])
        self.ig = np.searchsorted(self.t, g.t)
        self.ir = np.searchsorted(self.t, ramses_t)
        self.s_att = np.asarray(g.sigma_att, dtype=float)
        self.s_w = np.asarray(g.sigma_omega, dtype=float)
        self.F_img = ramses_F
        idx = case._index(self.t[:1])[0]
        tr = case.traj
        self.orbit = (np.array(tr.r_c[idx]), np.array(tr.v_c[idx]), float(self.t[0]))
        self.q0 = np.array(tr.q[idx])
        self.x11 = np.r_[np.zeros(3), tr.omega[idx], case.body.normalised_ratios]
        self.pert = perturbations_from(case.pert)
        self.max_step = float(max_step)

    def sensitivities(self, t_c, delta=None):
        """``Z`` (n, 6, 17): ``d(phi, omega)(t)/dx`` at the union's times, ``x = [phi0,
        omega0, rho, dN]`` at the first time (the change problem with unit sigmas)."""
        n = self.t.size
        split = split_times(self.t, t_c)
        arcs = tuple(AttitudeArc(tt, self.orbit, self.case.gm, max_step=self.max_step,
                                 perturbations=self.pert) for tt in (split[2], split[3]))
        ones = np.ones((n, 3))
        prob = ChangeProblem(arcs, t_c, np.tile(self.q0, (n, 1)), np.zeros((n, 3)), ones, ones,
                             self.q0, split)
        x = np.r_[self.x11, np.zeros(6) if delta is None else np.asarray(delta, dtype=float)]
        return -prob.evaluate(x)[1]

    def full_information(self, t_c, plan="ground + Ramses"):
        """The Fisher information (17, 17) in ``x`` (:meth:`sensitivities`): ``(F_att,
        F_omega)``. Its inverse loses the before arc when the after arc is ~1e10 more
        informative (ground + Ramses before perigee): :meth:`bound` eliminates locally."""
        use_g, use_r = plan.startswith("ground"), plan.endswith("Ramses")
        Z = self.sensitivities(t_c)
        Fa, Fw = np.zeros((17, 17)), np.zeros((17, 17))
        if use_g:
            Ja = Z[self.ig, 0:3, :] / self.s_att[:, :, None]
            Jw = Z[self.ig, 3:6, :] / self.s_w[:, :, None]
            Fa += np.einsum("kia,kib->ab", Ja, Ja)
            Fw += np.einsum("kia,kib->ab", Jw, Jw)
        if use_r:
            Zr = Z[self.ir, 0:3, :]
            Fa += np.einsum("kia,kij,kjb->ab", Zr, self.F_img, Zr)
        return Fa, Fw

    def _arc_information(self, t, first, Z, use_g, use_r, sel):
        """Information (11, 11) of the samples ``sel`` (indices into the union) whose
        sensitivities are ``Z[first + j]`` for the j-th of them."""
        F = np.zeros((Z.shape[2], Z.shape[2]))
        pos = np.searchsorted(t, self.t[sel]) - first
        if use_g:
            g = np.isin(sel, self.ig)
            k = np.searchsorted(self.t[self.ig], self.t[sel[g]])
            Ja = Z[pos[g], 0:3, :] / self.s_att[k][:, :, None]
            Jw = Z[pos[g], 3:6, :] / self.s_w[k][:, :, None]
            F += np.einsum("kia,kib->ab", Ja, Ja) + np.einsum("kia,kib->ab", Jw, Jw)
        if use_r:
            r = np.isin(sel, self.ir)
            k = np.searchsorted(self.t[self.ir], self.t[sel[r]])
            Zr = Z[pos[r], 0:3, :]
            F += np.einsum("kia,kij,kjb->ab", Zr, self.F_img[k], Zr)
        return F

    def bound(self, t_c, plan="ground + Ramses"):
        """The change bound of ``plan`` (:data:`PLANS`) at ``t_c``, or None when a side of
        ``t_c`` has no samples of it or its arc does not fix its 11 parameters.

        Local elimination (exact for the linearised model, well conditioned): the before arc
        fixes ``x_b = [phi, omega, rho-]`` at its first sample (information ``F_b``), the
        after arc ``x_a = [phi, omega+, rho+]`` at ``t_c`` (``F_a``), each in its own
        coordinates; the jump links them, ``x_a = T_b x_b + T_d dN`` (``S``, ``R`` of
        :class:`ChangeProblem` at ``dN = 0``), so ``Cov(dN) = (T_d^T (F_a^-1 + T_b F_b^-1
        T_b^T)^-1 T_d)^-1`` (``x_b`` marginalised)."""
        from ..invert.common.wls import inertia_matrix
        from ..invert.inertia.change import _CHANGE_UNIT
        use_g, use_r = plan.startswith("ground"), plan.endswith("Ramses")
        mask = np.zeros(self.t.size, bool)
        if use_g:
            mask[self.ig] = True
        if use_r:
            mask[self.ir] = True
        before = np.flatnonzero(mask & (self.t < t_c))
        after = np.flatnonzero(mask & (self.t >= t_c))
        if before.size < 2 or after.size < 2:
            return None
        tr, case = self.case.traj, self.case
        i0 = case._index(self.t[before[:1]])[0]
        tb = np.r_[self.t[before], t_c]
        Z0 = np.zeros((6, 11))
        Z0[0:3, 0:3] = np.eye(3)
        Z0[3:6, 3:6] = np.eye(3)
        rho = case.body.normalised_ratios
        arc1 = AttitudeArc(tb, self.orbit, case.gm, max_step=self.max_step,
                           perturbations=self.pert)
        q1, w1, Z1 = arc1.propagate(np.array(tr.q[i0]), np.array(tr.omega[i0]), rho, None, Z0)
        F_b = self._arc_information(tb, 0, Z1, use_g, use_r, before)
        ta = self.t[after]
        extra = ta[0] > t_c
        t2 = np.r_[t_c, ta] if extra else ta
        arc2 = AttitudeArc(t2, self.orbit, case.gm, max_step=self.max_step,
                           perturbations=self.pert)
        G0 = np.zeros((6, 11))
        G0[:, 0:6] = np.eye(6)
        _, _, G = arc2.propagate(q1[-1], w1[-1], rho, None, G0)
        F_a = self._arc_information(t2, 0, G, use_g, use_r, after)
        Zc = Z1[-1]
        Minv = np.linalg.inv(inertia_matrix(rho))
        T = np.zeros((11, 17))
        T[0:6, 0:11] = Zc
        for j in range(6):
            T[3:6, 11 + j] = -Minv @ _CHANGE_UNIT[j] @ w1[-1]
        T[6:11, 6:11] = np.eye(5)
        T[6:11, 11] = -rho
        T[6:11, 12:17] = np.eye(5)
        C_a, C_b = _inverse(F_a), _inverse(F_b)
        if C_a is None or C_b is None:
            return None
        Tb, Td = T[:, 0:11], T[:, 11:17]
        K = C_a + Tb @ C_b @ Tb.T
        info = Td.T @ np.linalg.solve(K, Td)
        C = _inverse(0.5 * (info + info.T))
        if C is None:
            return None
        return LocalBound(float(t_c), C, np.sqrt(np.diag(C)))


def _inverse(F, cond_max=1e14):
    """``F^-1`` by the eigen-decomposition of the unit-diagonal scaled ``F``; None when its
    condition exceeds ``cond_max`` (a direction the data do not fix)."""
    d = np.sqrt(np.diag(F))
    if np.any(d <= 0):
        return None
    w, V = np.linalg.eigh(F / np.outer(d, d))
    if w[0] <= w[-1] / cond_max:
        return None
    C = (V / w) @ V.T / np.outer(d, d)
    return 0.5 * (C + C.T)


class LocalBound:
    """Covariance (6, 6) of ``dN`` from :meth:`PlanInformation.bound`, with the directed and
    omnibus thresholds of :class:`~flybyinv.invert.inertia.change_bound.ChangeBound`."""

    def __init__(self, t_c, covariance, sigma):
        self.t_c, self.covariance, self.sigma = t_c, covariance, sigma

    def directed_sigma(self, g) -> float:
        g = np.asarray(g, dtype=float)
        return 1.0 / float(np.sqrt(g @ np.linalg.solve(self.covariance, g)))

    def omnibus_threshold(self, g, *, p=P5_TWO_SIDED, power=0.9, n_times=1) -> float:
        from scipy import stats
        from scipy.optimize import brentq
        q = stats.chi2.isf(p / n_times, 6)
        lam = brentq(lambda x: stats.ncx2.sf(q, 6, x) - power, 1e-6, 1e4)
        return float(np.sqrt(lam)) * self.directed_sigma(g)


def ramses_map(case, *, t_c_hours=None, progress=True) -> dict:
    """The map for the ground plan, ground + Ramses and Ramses alone (module docstring) at the
    plans' stated noise: per ``t_c`` the 5-sigma ``dI/Ixx`` per component and the slide mass
    (directed 5 sigma; omnibus: 6-dof LR at p = 5.7e-7, 90 % power)."""
    t_c_hours = T_C_HOURS_RAMSES if t_c_hours is None else t_c_hours
    body = case.body
    start, d = slide_geometry(body, case.scenario.body["semi_axes"])
    rt, rF, nl, _ = ramses_imaging(case)
    info = PlanInformation(case, rt, rF)
    eig = np.linalg.eigvalsh(rF)
    rows = []
    for h in t_c_hours:
        t_c = case.t_perigee + 3600.0 * h
        g = slide_direction(body, start, d, t_c)
        for plan in PLANS:
            b = info.bound(t_c, plan)
            row = {"t_c_after_perigee_h": h, "t_c_s": t_c, "plan": plan}
            if b is None:
                row.update({"testable": False, "dI_over_Ixx_5sigma": None,
                            "slide_mass_5sigma_kg": None, "slide_mass_omnibus_kg": None})
            else:
                sm = b.directed_sigma(g)
                row.update({"testable": True,
                            "dI_over_Ixx_5sigma": dict(zip(CHANGE_NAMES,
                                                           (5 * b.sigma).tolist())),
                            "slide_mass_5sigma_kg": 5 * sm,
                            "slide_mass_omnibus_kg": b.omnibus_threshold(g, p=P5_TWO_SIDED,
                                                                         power=0.9)})
            rows.append(row)
        if progress:
            got = {r["plan"]: r["slide_mass_5sigma_kg"] for r in rows
                   if r["t_c_after_perigee_h"] == h}
            print(f"  t_c = perigee {h:+g} h: slide at 5 sigma (kg) " + ", ".join(
                f"{k} {'untestable' if v is None else f'{v:.3g}'}" for k, v in got.items()),
                flush=True)
    return {
        "assumptions": __doc__.split("\n\n")[1].replace("\n", " "),
        "ramses": {"images": int(rt.size), "first_s": float(rt[0]), "last_s": float(rt[-1]),
                   "landmarks_per_image_median": float(np.median(nl)),
                   "attitude_sigma_per_image_rad_median": float(np.median(
                       1.0 / np.sqrt(eig[:, 0]))),
                   "attitude_sigma_per_image_best_axis_rad_median": float(np.median(
                       1.0 / np.sqrt(eig[:, 2])))},
        "slide_displacement_m": float(np.linalg.norm(d)),
        "t_perigee_s": case.t_perigee, "rows": rows}
