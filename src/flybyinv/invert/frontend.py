"""Front ends of the inversion: validate everything, then call a registered engine.

``invert_inertia`` (paper Sec. 2.4.1), ``invert_com_offset`` (Sec. 2.4.2) and ``invert`` (both,
in the paper's order). All validation happens here (one rule per raise, naming the parameter);
the engines trust their input.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import replace

import numpy as np

from .common import validate as V
from .common.estimate import ComOffsetEstimate, InertiaEstimate, InversionResult
from .common.trust import NOISE_FREE, STATUS_FORCE_MODEL, STATUS_MODEL_REJECTED, flag
from .registry import COM_METHODS, INERTIA_METHODS, MethodSpec


def _spec(registry, method, family) -> MethodSpec:
    if not isinstance(method, str) or method not in registry:
        raise V.EstimationError(f"`method` must be one of {sorted(registry)} for the {family}, "
                                f"got {method!r}")
    return registry[method]


def _options(spec, options, overrides: dict, method: str, family: str):
    """The estimator's options object from ``options=`` (an instance of its class, a dict or
    None) and keyword ``overrides``; an unknown or bad option raises EstimationError naming it."""
    cls, who = spec.options, f"invert_{family}(method={method!r})"
    given = dict(overrides) | (dict(options) if isinstance(options, Mapping) else {})
    if not spec.force_model and "perturbations" in given:
        raise V.EstimationError(f"{who} models a Kepler orbit and Earth's torque only; it has "
                                "no `perturbations` option (method='batch' for the inertia "
                                "and 'joint' or 'batch' for the offset fly any force model)")
    if options is None or isinstance(options, Mapping):
        if isinstance(options, Mapping) and overrides:
            both = sorted(set(options) & set(overrides))
            if both:
                raise V.EstimationError(f"{who}: {both} given both in `options` and as keywords")
        return cls.from_mapping(given, source=who)
    if not isinstance(options, cls):
        raise V.EstimationError(f"{who}: `options` must be a {cls.__name__} or a dict, got "
                                f"{type(options).__name__}")
    return options.replace(**overrides) if overrides else options


def _prepare(spec, obs, opts, method: str, family: str):
    """Check that the data record what the estimator needs and resolve its force model.

    Returns the options (``perturbations`` "data" replaced by the observations' own) and the
    provenance recorded in the estimate: ``force_model`` (the terms the estimator flew, or
    "kepler"), ``force_model_source`` ("data": the observations' own; "option": given by the
    caller) and ``data_force_model``; ``force_model_mismatch`` names the terms the estimator
    leaves out of the data's model (None when it matches)."""
    model = getattr(obs, "model", None)
    who = f"invert_{family}(method={method!r})"
    if model is not None:
        model.require(spec.needs, who)
    data_pert = None if model is None else model.perturbations
    data_name = "kepler" if data_pert is None else "+".join(data_pert.names)
    if spec.force_model:
        if not isinstance(opts.perturbations, str):
            used = V.perturbations_from(opts.perturbations)
            source = "option"
        else:
            used = data_pert
            opts = opts.replace(perturbations=data_pert)
            source = "data"
    else:
        used, source = None, "estimator (Kepler orbit, Earth's torque)"
    used_name = "kepler" if used is None else "+".join(used.names)
    same = used_name == data_name and (model is None or model.same_force_model(used))
    return opts, {"force_model": used_name, "force_model_source": source,
                  "data_force_model": data_name if model is not None else None,
                  "force_model_mismatch": None if (same or model is None) else
                  f"the data were made with {data_name}; {who} fitted {used_name} ({source})"}


def _finish(est, provenance: dict, win, gm_source: str, opts):
    """Record the options and the provenance; flag a force-model mismatch and noise-free data
    (no sigma)."""
    meta = {**est.meta, "gm_source": gm_source, **provenance}
    status, message = est.status, est.message
    mismatch = provenance["force_model_mismatch"]
    if mismatch is not None:
        text = (f"force-model mismatch: {mismatch}. At the data's precision the missing terms bias "
                "the estimate; fly the data's force model (the default of method='batch' / "
                "'joint') unless the mismatch is what you are studying")
        if status == STATUS_MODEL_REJECTED:
            text = "model rejected, most likely by the " + text
        if provenance["force_model_source"].startswith("estimator"):
            status = flag(meta, status, STATUS_FORCE_MODEL, text, stacklevel=3)
        else:   # an explicit choice: recorded, and named as the cause when the fit fails
            meta.setdefault("flags", []).append({"status": 0, "message": text})
        if status < 0:
            message = text
    if _noise_free(win):   # the number is exact to its model; its covariance is no sigma
        meta["noise_free_data"] = True
        meta.setdefault("flags", []).append({"status": 0, "message": NOISE_FREE})
    return replace(est, status=status, message=message, meta=meta, options=opts)


def _noise_free(win) -> bool:
    """Every sigma of the recorded observables is zero (the data are the true states)."""
    return not any(np.nansum(getattr(win, s)) for s in
                   ("sigma_r", "sigma_v", "sigma_att", "sigma_omega"))


def invert_inertia(obs, *, method: str = "paper-pso", window=None, gm=None, truth=None,
                   rng=None, options=None, **kw) -> InertiaEstimate:
    """Normalised inertia tensor from the Euler equation (paper Sec. 2.4.1, Eqs. 7, 12).

    Parameters
    ----------
    obs : Observations or duck-typed equivalent
        Needs ``t`` (uniform step), ``q``, ``omega``, ``r_o``; ``sigma_omega`` if noisy.
    method : str
        Key of :data:`INERTIA_METHODS`; ``"paper-pso"``: Euler residual + PSO
        (:func:`flybyinv.invert.inertia.euler_pso.paper_pso`).
    window : (float, float), optional
        ``(t_start, t_end)`` in s on ``obs.t``'s time base, inclusive; default all samples. The
        stencil drops ``order/2`` samples at each end of the window.
    gm : float, optional
        Earth's GM (m^3/s^2); default ``obs.meta['gm']``, else ``flybyinv.GM_EARTH``.
    truth : MassModel, (3, 3) tensor or (5,) ratios, optional
        For ``errors`` and for ``start="truth-centred"``; it never steers the default search.
    rng : numpy.random.Generator or int, optional
        Random source of the swarm (an int is recorded as ``seed``; None draws a recorded one).
    options : EstimatorOptions or dict, optional
        The method's options object (``INERTIA_METHODS[method].options``, e.g.
        :class:`~flybyinv.invert.inertia.batch_setup.BatchOptions`), or a dict of them.
    **kw
        Options as keywords (override ``options``). ``"paper-pso"``: ``order`` (stencil, 4), the reading of the paper's
        differentiation (issue 21; defaults: the five-point stencil on adjacent samples)
        ``diff_step`` (s, a whole multiple of the cadence; None: the cadence),
        ``savgol_window`` (odd number of samples of a Savitzky-Golay pre-smoothing of omega;
        None: none) and ``savgol_order`` (its degree, 3), ``search`` ("pso": the paper's
        swarm; "exact": the closed-form minimiser of the same fitness, status 4), ``start``
        ("prior-box" | "truth-centred"), ``diag_bounds`` (None: the physical box (0, 10]; (lo, hi) with
        hi > 1/2 otherwise), ``offdiag_bound`` (None: the bounds implied by positive
        definiteness, :func:`flybyinv.invert.inertia.euler_pso.prior_box`), ``bound_tol``
        (1e-4: a solution within this fraction of the box width of a bound is status -4),
        ``truth_sigma_rel``/``truth_sigma_abs`` (0.1, 1e-3), ``com_offset`` (known c in B, m),
        ``polish`` (False), ``snr_min`` (10), ``std_max_frac`` (0.01), and the PSO settings
        ``n_particles`` (50), ``max_iter`` (2000), ``w_start``/``w_end`` (0.8/0.4), ``c1``/``c2``
        (1.5), ``v_max_frac`` (0.2), ``ftol`` (1e-12), ``patience`` (100), ``xtol`` (1e-12),
        ``r_mode`` ("particle": scalar r1, r2 per particle as typeset in Eq. 17, rotation-
        invariant; "dimension": the textbook per-component draws, see
        :mod:`flybyinv.invert.common.pso`).
        ``"linear"`` / ``"integral"`` / ``"batch"``: ``moments3`` (False / False / "auto": fit
        the degree-3 moments and keep them when significant), ``com_offset`` ("fit"),
        ``snr_min``, ``std_max``; ``"linear"`` also ``order``, ``spacing``, ``trunc_tol``,
        ``reweight``, ``eiv_correction``, ``systematics`` (True: predicted truncation and
        errors-in-variables biases in the covariance); ``"batch"`` also ``max_step``,
        ``dense``, ``share_start``, ``step_tol``, ``start_stride`` (speed, issue 9); see each
        engine's docstring.

    Returns
    -------
    InertiaEstimate
        ``status < 0`` means "do not trust the number", each with a warning:
        -1/-2 not observable (ObservabilityWarning), -3 errors-in-variables regime (linear),
        -4 at a search-box bound (EstimateWarning naming ratio and bound), -5 model rejected by
        the adequacy test (ModelErrorWarning), -6 predicted bias above a fraction of sigma.
        ``flags`` (and ``to_dict()['flags']``) lists every check that fired;
        ``torque_degree`` says whether the degree-3 moments were fitted.

    Raises
    ------
    EstimationError
        Unknown ``method`` or option, ``window`` outside the data or too short for the stencil,
        non-finite or mis-shaped observation field (named), non-uniform ``t``, bad ``gm``,
        ``rng`` or ``truth``.

    Examples
    --------
    >>> est = invert_inertia(obs, window=(0.0, 8000.0), rng=1)      # doctest: +SKIP
    >>> est.x, est.errors, est.success                                # doctest: +SKIP
    """
    spec = _spec(INERTIA_METHODS, method, "inertia")
    opts = _options(spec, options, kw, method, "inertia")
    opts, provenance = _prepare(spec, obs, opts, method, "inertia")
    truth = V.inertia_truth(truth)
    opts.check_truth(truth)
    win = V.observation_window(obs, window)
    if spec.uses_stencil:
        opts = opts.replace(order=V.check_stencil(win, opts.order))
    gm, gm_source = V.resolve_gm(gm, obs)
    gen, seed = V.normalise_rng(rng)
    est = spec.engine(win, gm=gm, truth=truth, gen=gen, seed=seed, options=opts)
    return _finish(est, provenance, win, gm_source, opts)


def invert_com_offset(obs, *, bounds, inertia=None, method: str = "paper-pso", window=None,
                      gm=None, truth=None, rng=None, options=None, **kw) -> ComOffsetEstimate:
    """Centre-of-mass offset from a Kepler-orbit fit (paper Sec. 2.4.2, Eqs. 13–16).

    Parameters
    ----------
    obs : Observations or duck-typed equivalent
        Needs ``t``, ``r_o``, ``v_o``, ``q``, ``omega``; ``sigma_r`` if noisy.
    bounds : MassModel or array_like, shape (3, 2)
        Search box in B (m): the body's bounding box (of its points) or ``[[lo, hi], ...]``.
    inertia : InertiaEstimate or (5,) ratios, optional
        The fixed inertia of the paper's sequence; recorded, not used by Eqs. 13–16.
    method : str
        Key of :data:`COM_METHODS`; ``"paper-pso"``: :func:`flybyinv.invert.offset.kepler_fit.paper_pso`.
    window, gm, rng
        As :func:`invert_inertia` (no uniform sampling needed).
    truth : MassModel or (3,) offset (m), optional
        For ``errors`` (absolute, m).
    options : EstimatorOptions or dict, optional
        The method's options object (``COM_METHODS[method].options``), or a dict of them.
    **kw
        Options as keywords (override ``options``). ``"paper-pso"``: ``x0`` (initial swarm (n_particles, 3)), ``std_max_frac`` (0.01),
        ``bound_tol`` (1e-4), ``objective`` ("auto": the PSO minimises a cubic surrogate of
        Eq. 16 checked against the exact objective, ~30x faster at 20,000 samples; "exact"),
        and the PSO settings of :func:`invert_inertia`. ``"joint"``: ``velocities``,
        ``std_max_frac``, ``max_nfev``; ``"batch"``: those and ``moments3`` ("auto"),
        ``max_step``.

    Returns
    -------
    ComOffsetEstimate
        Status codes as :func:`invert_inertia` (-2, -4, -5).

    Raises
    ------
    EstimationError
        As :func:`invert_inertia`, and a missing or malformed ``bounds``.
    """
    spec = _spec(COM_METHODS, method, "centre-of-mass offset")
    opts = _options(spec, options, kw, method, "com_offset")
    opts, provenance = _prepare(spec, obs, opts, method, "com_offset")
    truth = V.com_truth(truth)
    opts.check_truth(truth)
    box = V.com_bounds(bounds)
    if isinstance(inertia, InertiaEstimate):
        inertia = np.array(inertia.x)
    win = V.observation_window(obs, window)
    gm, gm_source = V.resolve_gm(gm, obs)
    gen, seed = V.normalise_rng(rng)
    est = spec.engine(win, gm=gm, bounds=box, inertia=inertia, truth=truth, gen=gen, seed=seed,
                      options=opts)
    return _finish(est, provenance, win, gm_source, opts)


def invert(obs, body_or_bounds, *, inertia_method: str = "paper-pso",
           com_method: str = "paper-pso", window=None, com_window=None, gm=None, truth=None,
           rng=None, inertia_options=None, com_options=None,
           com_first: bool = False) -> InversionResult:
    """Both inversions in the paper's order: inertia (Sec. 2.4.1), then the offset (Sec. 2.4.2).

    Parameters
    ----------
    obs : Observations or duck-typed equivalent
    body_or_bounds : MassModel or array_like, shape (3, 2)
        The shape model (its bounding box bounds the offset search) or the box itself (m, B).
    inertia_method, com_method : str
        Keys of :data:`INERTIA_METHODS` and :data:`COM_METHODS`.
    window : (float, float), optional
        Window of both fits (s); ``com_window`` overrides it for the offset.
    truth : MassModel, optional
        Truth of both (for errors only; it is not taken from ``body_or_bounds``).
    rng : Generator or int, optional
        Two seeds are drawn from it, one per fit (both recorded).
    inertia_options, com_options : EstimatorOptions or dict, optional
        The methods' options (objects of their classes, or dicts), passed on.
    com_first : bool
        False (the paper's order): inertia, then the offset with the inertia fixed. True: the
        offset first, then the inertia with ``com_offset`` set to it, which removes the
        ``r_o``-for-``r_c`` model error of the torque (~1e-5 relative on small products of
        inertia near perigee for a 20 m offset). Harmless reordering: Eqs. 13–16 do not involve
        the inertia.

    Returns
    -------
    InversionResult
    """
    gen, _ = V.normalise_rng(rng)
    seeds = [int(s) for s in gen.integers(0, 2 ** 63 - 1, size=2)]
    c_window = window if com_window is None else com_window

    def com(inertia):
        return invert_com_offset(obs, bounds=body_or_bounds, inertia=inertia, method=com_method,
                                 window=c_window, gm=gm, truth=truth, rng=seeds[1],
                                 options=com_options)

    est_c = com(None) if com_first else None
    first = {}
    if com_first:
        given = (inertia_options.changed() if hasattr(inertia_options, "changed")
                 else dict(inertia_options or {}))
        if "com_offset" in given:
            raise V.EstimationError("`com_first=True` sets the inertia fit's `com_offset`; do "
                                    "not pass it in `inertia_options` as well")
        first = {"com_offset": np.array(est_c.x)}
    est_i = invert_inertia(obs, method=inertia_method, window=window, gm=gm, truth=truth,
                           rng=seeds[0], options=inertia_options, **first)
    if not com_first:
        est_c = com(est_i)
    return InversionResult(inertia=est_i, com_offset=est_c)
