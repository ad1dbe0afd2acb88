"""A body whose mass distribution changes at one instant (issue 20: a tidally triggered slide).

Model. At ``t_c`` (s past the epoch) material moves inside or on the body: the inertia tensor
about the centre of mass steps from ``I-`` to ``I+ = I- + dI`` and the centre-of-mass offset from
the reference point (B frame) from ``c-`` to ``c+ = c- + dc``. The step is instantaneous on the
scale of the arc (a slide lasting minutes, against tidal and rotation time scales of hours) and
internal: no external impulse acts, so

* the centre of mass keeps its inertial state: ``r_c``, ``v_c`` continuous (linear momentum);
* the attitude ``q`` (B -> N) is continuous;
* the spin angular momentum about the centre of mass is conserved, ``L = R I omega`` in N:
  ``omega+ = I+^-1 I- omega-`` (B, with ``R`` continuous);
* the *reference point* the observer tracks jumps: ``r_o = r_c - R c`` changes by ``-R dc``,
  and ``v_o = v_c - R (omega × c)`` by ``-R (omega+ × c+ - omega- × c-)``.

Two ways to give the step (:class:`MassChange`): a tensor ``dI`` (kg m^2, B, about the respective
centres of mass) with an offset ``dc`` (m, B) -- the degree-3 and 4 integrals are then kept as
they were -- or :meth:`MassChange.slide`: a mass ``m`` (kg) carried from a point ``a`` to
``b = a + d`` (m, B, relative to the reference point) of a body, whose every integral up to
degree 4 follows exactly (the removed and added point masses, about the new centre of mass).

:func:`propagate_with_change` integrates to ``t_c`` with the body before, applies the step, and
integrates on with the body after; what an observer sees of
such a trajectory through :func:`reference_shift` (the reference point's jump included;
:func:`flybyinv.observe.changing.observe_with_change`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from math import comb

import numpy as np

from .._values import frozen_array
from ..body.mass_model import MassModel, MassProperties
from ..core.multiindex import MAX_DEGREE, index_of, inertia_tensor_from_integrals, multi_indices
from ..core.rotation import quats_to_matrices
from .initial import InitialState
from .models import DirectSumGravity
from .propagate import propagate
from .trajectory import Trajectory

INERTIA_COMPONENTS = ("Ixx", "Iyy", "Izz", "Ixy", "Ixz", "Iyz")
"""Order of the six independent entries of a symmetric tensor change (as ``euler.PARAMETERS``)."""


def tensor_from_components(v) -> np.ndarray:
    """Symmetric (3, 3) from ``[xx, yy, zz, xy, xz, yz]``."""
    xx, yy, zz, xy, xz, yz = np.asarray(v, dtype=float)
    return np.array([[xx, xy, xz], [xy, yy, yz], [xz, yz, zz]])


def components_of(T) -> np.ndarray:
    """``[xx, yy, zz, xy, xz, yz]`` of a (3, 3) tensor."""
    T = np.asarray(T, dtype=float)
    return np.array([T[0, 0], T[1, 1], T[2, 2], T[0, 1], T[0, 2], T[1, 2]])


def shift_integrals(T: np.ndarray, s, max_degree: int = MAX_DEGREE) -> np.ndarray:
    """Integrals ``sum m (d - s)^alpha`` about a point ``s`` (m, B, relative to the old centre)
    from ``T_beta = sum m d^beta`` (graded order): the multinomial expansion
    ``(d - s)^alpha = sum_{beta <= alpha} prod_i C(alpha_i, beta_i) d_i^beta_i (-s_i)^(alpha_i
    - beta_i)``."""
    T = np.asarray(T, dtype=float)
    s = np.asarray(s, dtype=float)
    idx = multi_indices(max_degree)
    out = np.zeros_like(T)
    for p, a in enumerate(idx):
        acc = 0.0
        for b0 in range(a[0] + 1):
            for b1 in range(a[1] + 1):
                for b2 in range(a[2] + 1):
                    coef = (comb(a[0], b0) * comb(a[1], b1) * comb(a[2], b2)
                            * (-s[0]) ** (a[0] - b0) * (-s[1]) ** (a[1] - b1)
                            * (-s[2]) ** (a[2] - b2))
                    acc += coef * T[index_of(b0, b1, b2)]
        out[p] = acc
    return out


def _point_integrals(x, m, max_degree=MAX_DEGREE) -> np.ndarray:
    idx = multi_indices(max_degree)
    x = np.asarray(x, dtype=float)
    return m * np.prod(x[None, :] ** idx, axis=1)


def _integrals_from_tensor(I) -> np.ndarray:
    """Degree-2 integrals ``sum m d d^T = tr(I)/2 E - I`` in graded order (positions 4..9);
    linear in ``I``, so also the change of the integrals of a change ``dI``."""
    J = 0.5 * np.trace(I) * np.eye(3) - I
    return np.array([J[0, 0], J[0, 1], J[0, 2], J[1, 1], J[1, 2], J[2, 2]])


@dataclass(frozen=True)
class MassChange:
    """An instantaneous redistribution of the body's mass at ``t_c`` (module docstring).

    Parameters
    ----------
    t_c : float
        Time of the change (s past the epoch).
    delta_inertia : (3, 3)
        ``I+ - I-`` (kg m^2, B axes; each tensor about its own centre of mass).
    delta_com : (3,)
        ``c+ - c-`` (m, B): the centre of mass moves by this relative to the reference point.
    delta_integrals : (35,), optional
        ``T+ - T-`` of every integral to degree 4 (graded order, about the respective centres);
        :meth:`slide` fills it. None: degrees 3 and 4 unchanged, degree 2 from ``delta_inertia``.
    meta : dict
        Provenance (the slide's mass, points and displacement).
    """

    t_c: float
    delta_inertia: np.ndarray
    delta_com: np.ndarray = field(default_factory=lambda: np.zeros(3))
    delta_integrals: np.ndarray | None = None
    meta: dict = field(default_factory=dict)

    def __post_init__(self):
        if not (isinstance(self.t_c, (int, float, np.floating)) and math.isfinite(self.t_c)):
            raise ValueError(f"`t_c` must be a finite time in s, got {self.t_c!r}")
        dI = frozen_array("delta_inertia", self.delta_inertia, (3, 3))
        if not np.all(np.isfinite(dI)) or np.abs(dI - dI.T).max() > 1e-12 * max(
                np.abs(dI).max(), 1e-300):
            raise ValueError("`delta_inertia` must be a finite symmetric (3, 3) tensor (kg m^2)")
        dc = frozen_array("delta_com", self.delta_com, (3,))
        if not np.all(np.isfinite(dc)):
            raise ValueError("`delta_com` must be a finite (3,) vector (m, B)")
        object.__setattr__(self, "t_c", float(self.t_c))
        object.__setattr__(self, "delta_inertia", dI)
        object.__setattr__(self, "delta_com", dc)
        if self.delta_integrals is not None:
            object.__setattr__(self, "delta_integrals",
                               frozen_array("delta_integrals", self.delta_integrals, (35,)))
        object.__setattr__(self, "meta", dict(self.meta))

    @classmethod
    def slide(cls, body: MassModel, t_c: float, mass: float, start, displacement) -> MassChange:
        """A mass ``mass`` (kg) carried from ``start`` to ``start + displacement`` (m, B,
        relative to the reference point; e.g. a surface point and a downslope vector), exact
        to degree 4: ``T+ = shift(T-, dc) - m (a - c+)^alpha + m (b - c+)^alpha``,
        ``dc = m (b - a) / M``."""
        a = np.asarray(start, dtype=float)
        d = np.asarray(displacement, dtype=float)
        if a.shape != (3,) or d.shape != (3,) or not np.all(np.isfinite(np.r_[a, d])):
            raise ValueError("`start` and `displacement` must be finite (3,) vectors (m, B)")
        if not (math.isfinite(mass) and 0 <= mass < body.total_mass):
            raise ValueError(f"`mass` must be in [0, total mass = {body.total_mass:.4g}) kg, "
                             f"got {mass!r}")
        b = a + d
        M = body.total_mass
        c0 = np.asarray(body.com_offset, dtype=float)
        dc = mass * d / M
        T0 = np.array(body.inertia_integrals)
        T1 = (shift_integrals(T0, dc) - _point_integrals(a - c0 - dc, mass)
              + _point_integrals(b - c0 - dc, mass))
        T1[1:4] = 0.0  # about the new centre of mass (exact to rounding)
        dI = inertia_tensor_from_integrals(T1) - inertia_tensor_from_integrals(T0)
        return cls(t_c, 0.5 * (dI + dI.T), dc, T1 - T0,
                   meta={"kind": "slide", "mass_kg": float(mass), "start_m": a.tolist(),
                         "displacement_m": d.tolist()})

    def body_after(self, body: MassModel) -> MassModel:
        """The body after the change: exact mass properties ``I+``, ``c+``, ``T+`` (the points
        are kept as an illustration; fly it with mass-moment gravity)."""
        T0 = np.array(body.inertia_integrals)
        I1 = np.array(body.inertia_tensor) + self.delta_inertia
        if self.delta_integrals is not None:
            T1 = T0 + self.delta_integrals
        else:  # degree 2 moved by dI (linear: dI = 0 leaves T bit for bit), 3 and 4 kept
            T1 = T0.copy()
            T1[4:10] = T0[4:10] + _integrals_from_tensor(self.delta_inertia)
        if np.any(np.linalg.eigvalsh(I1) <= 0):
            raise ValueError("`delta_inertia` leaves a tensor that is not positive definite")
        vol = body.exact.volume if body.exact is not None else float("nan")
        ex = MassProperties(total_mass=body.total_mass, volume=vol,
                            com_offset=np.asarray(body.com_offset) + self.delta_com,
                            inertia_tensor=I1, inertia_integrals=T1, source="mass change",
                            meta=dict(self.meta))
        return MassModel(body.points, body.masses, name=f"{body.name} after change",
                         meta={**body.meta, "mass_change": self.to_meta()}, exact=ex)

    def omega_after(self, body: MassModel, omega_before) -> np.ndarray:
        """``omega+ = I+^-1 I- omega-`` (rad/s, B): the spin angular momentum conserved."""
        I0 = np.array(body.inertia_tensor)
        return np.linalg.solve(I0 + self.delta_inertia, I0 @ np.asarray(omega_before, float))

    def relative(self, body: MassModel) -> np.ndarray:
        """``dI / Ixx-`` as ``[xx, yy, zz, xy, xz, yz]`` (the parameters the fit estimates)."""
        return components_of(self.delta_inertia) / float(body.inertia_tensor[0, 0])

    def to_meta(self) -> dict:
        return {"t_c_s": self.t_c, "delta_inertia_kg_m2": self.delta_inertia.tolist(),
                "delta_com_m": self.delta_com.tolist(), **self.meta}


def propagate_with_change(body: MassModel, initial: InitialState, t_end: float,
                          change: MassChange, *, t_start: float = 0.0, output_step=None,
                          t_eval=None, **kwargs) -> Trajectory:
    """:func:`~flybyinv.dynamics.propagate` across a :class:`MassChange` (forward in time).

    Integrates ``[t_start, t_c]`` with ``body``, applies the step (module docstring: ``r_c``,
    ``v_c``, ``q`` continuous, ``omega+ = I+^-1 I- omega-``) and integrates ``[t_c, t_end]`` with
    :meth:`MassChange.body_after`; other options as ``propagate`` (mass-moment gravity only).
    The samples are those of ``output_step`` (or ``t_eval``); one at ``t_c`` holds the state
    after the change. ``meta["mass_change"]`` records the step and the tensors before/after.
    """
    if isinstance(kwargs.get("gravity"), DirectSumGravity):
        raise TypeError("`gravity` DirectSumGravity: a mass change is flown with "
                         "MassMomentGravity (the body after the change is its moments)")
    if not isinstance(change, MassChange):
        raise TypeError("`change` must be a MassChange")
    t_c = change.t_c
    if not (t_start < t_c < t_end):
        raise ValueError(f"`change.t_c` ({t_c} s) must lie inside (t_start, t_end) = "
                         f"({t_start}, {t_end}) s (forward propagation)")
    integ = kwargs.get("integrator")
    if t_eval is None:
        if output_step is None:
            output_step = getattr(integ, "dt", 5.0) if integ is not None else 5.0
        n = math.floor((t_end - t_start) / output_step + 1e-9)
        grid = t_start + output_step * np.arange(n + 1)
    else:
        grid = np.asarray(t_eval, dtype=float)
    before, after = grid[grid < t_c], grid[grid >= t_c]
    if after.size == 0:
        raise ValueError(f"no output sample at or after `t_c` = {t_c} s")
    first = propagate(body, initial, t_c, t_start=t_start, t_eval=np.r_[before, t_c], **kwargs)
    w_minus = np.array(first.omega[-1])
    body1 = change.body_after(body)
    mid = InitialState(r_c=first.r_c[-1], v_c=first.v_c[-1], q=first.q[-1],
                       omega=change.omega_after(body, w_minus))
    second = propagate(body1, mid, float(after[-1]) if after[-1] > t_c else t_end,
                       t_start=t_c, t_eval=np.r_[t_c, after[after > t_c]], **kwargs)
    keep = slice(1, None) if after[0] > t_c else slice(None)
    k = before.size
    meta = dict(first.meta)
    meta.update({
        "mass_change": change.to_meta(),
        "inertia_tensor_before": np.array(body.inertia_tensor).tolist(),
        "inertia_tensor_after": np.array(body1.inertia_tensor).tolist(),
        "com_offset_before": np.array(body.com_offset).tolist(),
        "com_offset_after": np.array(body1.com_offset).tolist(),
        "omega_before_after": [w_minus.tolist(), np.array(mid.omega).tolist()],
        "wall_time_s": first.meta.get("wall_time_s", 0.0) + second.meta.get("wall_time_s", 0.0),
    })
    return Trajectory(t=np.r_[first.t[:k], second.t[keep]],
                      r_c=np.vstack([first.r_c[:k], second.r_c[keep]]),
                      v_c=np.vstack([first.v_c[:k], second.v_c[keep]]),
                      q=np.vstack([first.q[:k], second.q[keep]]),
                      omega=np.vstack([first.omega[:k], second.omega[keep]]), meta=meta)


def reference_shift(trajectory: Trajectory, change: MassChange) -> Trajectory:
    """The trajectory an observer of the reference point sees as if ``c`` stayed ``c-``: after
    ``t_c`` the centre-of-mass state is moved by ``-R dc`` and ``-R (omega × dc)``, so that
    ``r_c' - R c- = r_c - R c+`` (design.md observables); used by
    :func:`flybyinv.observe.changing.observe_with_change`."""
    t = np.asarray(trajectory.t)
    after = t >= change.t_c
    R = quats_to_matrices(np.ascontiguousarray(trajectory.q))
    dc = np.asarray(change.delta_com)
    w = np.asarray(trajectory.omega)
    dr = np.where(after[:, None], np.einsum("kij,j->ki", R, dc), 0.0)
    dv = np.where(after[:, None], np.einsum("kij,kj->ki", R, np.cross(w, dc)), 0.0)
    return replace(trajectory, r_c=np.asarray(trajectory.r_c) - dr,
                   v_c=np.asarray(trajectory.v_c) - dv)

