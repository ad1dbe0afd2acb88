"""Batch least squares of the attitude arc ("batch"; issue 4, item 4).

Maximum likelihood under the noise model: the rotation is propagated from the unknowns

    x = [phi0 (3, rad), omega0 (3, rad/s), ratios (5), u (7, m; with ``moments3``)]

(``q(t0) = q_ref ⊗ exp(phi0)``, body-frame rotation vector; ``omega(t0)`` in B; ratios
``[Iyy, Izz, Ixy, Ixz, Iyz] / Ixx``; ``u`` the observable degree-3 moments of
:mod:`flybyinv.invert.common.moments3`) with Euler's equation and the gravity-gradient torque (degree 2,
or 3 with ``moments3``) along the centre-of-mass orbit, and fitted to the observed attitude and
angular velocity, each residual divided by its 1-sigma::

    attitude:  Log(q_model(t_k)^-1 ⊗ q_obs(t_k)) / sigma_att       (body-frame rotation vector)
    omega:     (omega_obs(t_k) - omega_model(t_k)) / sigma_omega

Gauss-Newton on a continuous arc (issue 23; Levenberg–Marquardt,
``scipy.optimize.least_squares``, when it does not settle, and for the staged starts) with the
exact Jacobian from the variational equations, integrated alongside the attitude by the compiled RK4 kernel
:func:`flybyinv.core.invert.attitude_dense.propagate_attitude_dense`
(:mod:`flybyinv.invert.inertia.batch_problem`). Started from the closed-form estimate
(:mod:`flybyinv.invert.inertia.linear`), the first observed attitude and angular velocity.

Starts (``starts``, issue 16 item 2). On a continuous arc the degree-3 fit starts from the
closed form and the degree-2 refit from its solution (one start). On passes with gaps
(tracking plans) the closed form can be far off — on the Goldstone plan of 2029 it has no lunar
torque and the lunar pass puts it 1e-2 off — and the degree-3 fit from it lands in a wrong
basin; there the fit is *staged* (:mod:`flybyinv.invert.inertia.batch_starts`): a degree-2 first
pass (several starts when the closed form is unreliable), the degree-3 fit from its solution,
a fall-back to degree 2 when the degree-3 fit is rejected, and a per-pass adequacy test. A
continuous-arc fit whose result the adequacy test rejects is retried staged.

Speed (issue 9). The RK4 steps follow the dynamics, not the samples (``dense=True``, default):
graded by the rotation and the tidal time scale ``|r|/|v|``
(:func:`flybyinv.invert.attitude.graded_steps`, tens to hundreds of seconds), the samples between
the nodes from the cubic Hermite dense output, and the grid checked a posteriori by step halving
(:func:`flybyinv.invert.attitude.checked_arc`): the propagation error, whitened by the data's
sigmas, has norm <= ``step_tol`` (0.01), so no fitted parameter moves by more than 1 % of its
sigma. Noise-free data (sigmas at the rounding floor) and data too precise for any longer step
use the samples' grid (each interval cut into steps <= ``max_step``, default 5 s, the paper's),
which ``dense=False`` restores. With ``moments3="auto"`` the degree-2 refit reuses the degree-3
fit's orbit, grid and solution as its start (``share_start=True``) instead of recomputing the
closed-form start; the covariance comes from the Jacobian at the solution (cached by ``x``).

The orbit comes from the joint centre-of-mass fit (:mod:`flybyinv.invert.offset.joint`, Kepler from the
fitted ``r_c(t0), v_c(t0)``), and its uncertainty reaches the covariance as a *consider*
covariance: ``P = P_x + S P_orbit S^T`` with ``S = -(J^T J)^-1 J^T J_orbit``, ``J_orbit`` the
sensitivity of the whitened residuals to the six orbit parameters (same variational kernel, the
orbit's state-transition matrix at the nodes as forcing).
"""

from __future__ import annotations

import warnings

import numpy as np

from ...errors import EstimationError
from ..common.estimate import InertiaEstimate
from ..common.options import force_model
from ..common.segments import has_gaps
from ..common.trust import STATUS_MODEL_REJECTED, fit_torque_degree, moments3_mode
from .batch_fit import PAPER_STEP, STATUS, ArcFit  # noqa: F401  (the estimator's tables)
from .batch_problem import BatchProblem  # noqa: F401  (imported from here by tests, offset)
from .batch_setup import BatchOptions, normal_inverse
from .batch_starts import prefer_staged, staged_fit

_normal_inverse = normal_inverse  # the name other modules import


def batch(win, *, gm, truth=None, gen=None, seed=None,
          options: BatchOptions | None = None) -> InertiaEstimate:
    """Engine of ``invert_inertia(method="batch")`` (module docstring; :class:`BatchOptions`);
    see :func:`fit_attitude_arc`. ``options.mass_change_check``: candidate times ``t_c`` (s) of a
    change in the mass distribution, tested on the result
    (:func:`flybyinv.invert.inertia.change_bound.flag_mass_change`; status -8 when
    significant)."""
    o = BatchOptions() if options is None else options
    est, _, _ = fit_attitude_arc(win, gm=gm, truth=truth, gen=gen, seed=seed, options=o)
    if o.mass_change_check is not None:
        from .change_bound import flag_mass_change  # builds on this module's set-up
        est = flag_mass_change(est, win, gm=gm, t_grid=o.mass_change_check, orbit=o.orbit,
                               perturbations=force_model(o.perturbations))
    return est


def fit_attitude_arc(win, *, gm, truth=None, gen=None, seed=None,
                     options: BatchOptions | None = None):
    """The batch fit; returns ``(InertiaEstimate, q_fit (n, 4), omega_fit (n, 3))``.

    The options (:class:`BatchOptions`) that shape the strategy:

    * ``moments3`` "auto" (default): fit the degree-3 moments and keep them when significant
      (:func:`flybyinv.invert.common.trust.fit_torque_degree`); staged, also when the ratios
      move between the degrees beyond their sigma or an octupole under 10 m would bias the
      degree-2 ratios by 0.3 sigma (:func:`flybyinv.invert.inertia.batch_starts.choose_degree`).
    * ``starts`` "closed-form": the degree-3 fit from the closed-form estimate, then
      (``moments3="auto"``) the degree-2 refit from it — one start, the fast path on continuous
      arcs. "staged": a degree-2 first pass (several starts when the closed form is
      unreliable), then the degree-3 fit started from it, with a fall-back to the degree-2
      answer (:func:`flybyinv.invert.inertia.batch_starts.staged_fit`). "auto" (default):
      staged on data with gaps; on continuous arcs the closed-form path, staged again when its
      result is rejected by the model-adequacy test.
    * ``gen`` (numpy.random.Generator, optional): source of the staged pass's random starts
      (drawn only when the deterministic starts do not agree; the draws are recorded). None:
      ``default_rng(seed)`` (``seed`` None: 0).
    """
    o = BatchOptions() if options is None else options
    kw = {"win": win, "gm": gm, "truth": truth, "seed": seed, "options": o}
    gen = np.random.default_rng(0 if seed is None else seed) if gen is None else gen
    if o.starts == "staged" or (o.starts == "auto" and has_gaps(win.t)):
        return staged_fit(ArcFit(**kw), o.moments3, gen, o.n_starts)[:3]
    res = fit_torque_degree(_fit_fixed, o.moments3,
                            warm=_shared_from if o.share_start else None, **kw)
    if (o.starts == "auto" and o.start is None and moments3_mode(o.moments3) == "auto"
            and res[0].status == STATUS_MODEL_REJECTED):
        # the closed-form start may have led the fit into a wrong basin: degree 2 first, on
        # the same orbit
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            alt = staged_fit(ArcFit(**kw, orbit_record=res[3]["orbit"]), o.moments3, gen,
                             o.n_starts)
        if prefer_staged(res[0], alt[0]):
            for w in caught:
                warnings.warn(w.message, w.category, stacklevel=2)
            return alt[:3]
        res[0].meta["staged_retry"] = {"status": alt[0].status, "fitness": alt[0].fitness,
                                       "kept": False}
    return res[:3]


def _shared_from(res):
    """Overrides of the degree-2 refit: the degree-3 fit's orbit, grid and solution."""
    return {"shared": res[3]}


def _fit_fixed(*, degree3, shared=None, **kw):
    """The batch fit at a fixed torque degree from the closed-form (or given) start
    (:func:`fit_attitude_arc`); ``shared``: orbit, grid and start from a previous fit of the
    same data (``share_start``). Returns ``(estimate, q_fit, omega_fit, shared record)``."""
    fit = ArcFit(**kw, orbit_record=None if shared is None else shared["orbit"])
    win, start = fit.win, fit.options.start
    n_m = 7 if degree3 else 0
    x_att = np.r_[np.zeros(3), win.omega[0]]
    if shared is not None:
        x_att = np.array(shared["x"][0:6])
        x_ratio = np.array(shared["x"][6:11])
        u0 = np.array(shared["x"][11:11 + n_m]) if n_m else np.zeros(0)
        if u0.size != n_m:
            u0 = np.zeros(n_m)
        fit.arc, fit.step_info = shared["arc"], shared["step"]
        label = "degree-3 fit (shared start)"
    elif start is None:
        lin = fit.closed_form(degree3)
        x_ratio = np.array(lin.x) if lin is not None else None
        u0 = (np.array(lin.meta["moments3"]["coordinates"]) if (lin is not None and degree3)
              else np.zeros(n_m))
        label = "linear (closed form)"
    else:
        x_ratio = np.array(getattr(start, "x", start), dtype=float)
        u0 = np.zeros(n_m)
        label = "given"
    if x_ratio is None or not np.all(np.isfinite(x_ratio)):
        raise EstimationError("the batch fit needs starting ratios: the closed-form start "
                              "failed (non-uniform sampling?); pass `start=` (5,) ratios")
    fit.make_arc(x_att, x_ratio, u0)
    prob = fit.problem(n_m)
    res = prob.solve(np.r_[x_att, x_ratio, u0], fit.options.max_nfev, method=fit.solver,
                     orbit_columns=fit.orbit_columns())
    return fit.finish(prob, res, label, x_ratio)
