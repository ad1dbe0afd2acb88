"""The propagated state of the body's centre of mass and attitude."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .._values import frozen_array


@dataclass(frozen=True, slots=True)
class Trajectory:
    """Sampled state ``[r_c, v_c, q, omega]`` (paper Eqs. 3–6, docs/design.md §6, §10).

    Parameters
    ----------
    t : ndarray, shape (n,)
        Time since the scenario epoch (s), strictly increasing.
    r_c, v_c : ndarray, shape (n, 3)
        Centre-of-mass position (m) and velocity (m/s) in the inertial frame N.
    q : ndarray, shape (n, 4)
        Attitude quaternion, scalar first, rotating B into N.
    omega : ndarray, shape (n, 3)
        Angular velocity of B relative to N, in B (rad/s).
    meta : dict
        Gravity model, integrator and its settings, GM (m^3/s^2), scenario name, wall time;
        optionally ``inertia_tensor`` (3, 3) in B, used by the spin outputs when no inertia is
        passed.

    Spin outputs: :attr:`spin_period`, :attr:`spin_axis_radec`, and, with the body's inertia,
    :meth:`angular_momentum`, :meth:`rotational_energy`, :meth:`energy_ratio`,
    :meth:`nutation_angle`, :meth:`obliquity`, :meth:`spin_history` (all of them plus the
    osculating torque-free P_phi, P_psi and L pole per sample) and :meth:`spin_change`
    (pre-/post-encounter). Conventions: :mod:`flybyinv.dynamics.spin`.

    Examples
    --------
    >>> from flybyinv.dynamics.spin import PUBLISHED_SPINS
    >>> st = PUBLISHED_SPINS["pravec2014"].state()
    >>> tr = Trajectory([0.0], [[4e7, 0, 0]], [[0, 3e3, 0]], [st.q], [st.omega])
    >>> round(float(tr.spin_history(st.inertia).p_phi[0]) / 3600, 2)
    27.38
    """

    t: np.ndarray
    r_c: np.ndarray
    v_c: np.ndarray
    q: np.ndarray
    omega: np.ndarray
    meta: dict = field(default_factory=dict)

    def __post_init__(self):
        t = frozen_array("t", self.t, (-1,))
        n = t.shape[0]
        if n > 1 and not np.all(np.diff(t) > 0):
            raise ValueError("`t` must be strictly increasing")
        set_ = object.__setattr__
        set_(self, "t", t)
        set_(self, "r_c", frozen_array("r_c", self.r_c, (n, 3)))
        set_(self, "v_c", frozen_array("v_c", self.v_c, (n, 3)))
        set_(self, "q", frozen_array("q", self.q, (n, 4)))
        set_(self, "omega", frozen_array("omega", self.omega, (n, 3)))
        set_(self, "meta", dict(self.meta))

    def __len__(self) -> int:
        return int(self.t.shape[0])

    def __repr__(self) -> str:
        """One line with the shapes and units (no array dump; the arrays are attributes)."""
        n = len(self)
        span = f"t {self.t[0]:.6g}..{self.t[-1]:.6g} s" if n else "empty"
        model = ", ".join(str(self.meta[k]) for k in ("gravity", "integrator")
                          if isinstance(self.meta.get(k), str))
        return (f"<Trajectory: {n} samples, {span}; r_c ({n}, 3) m, v_c ({n}, 3) m/s in N; "
                f"q ({n}, 4) B->N; omega ({n}, 3) rad/s in B"
                + (f"; {model[:60]}" if model else "") + ">")

    @property
    def states(self) -> np.ndarray:
        """Packed states (n, 13): ``[r_c, v_c, q, omega]``."""
        return np.hstack([self.r_c, self.v_c, self.q, self.omega])

    @property
    def distance(self) -> np.ndarray:
        """Geocentric distance of the centre of mass ``|r_c|`` (m), shape (n,)."""
        return np.linalg.norm(self.r_c, axis=1)

    # --- spin outputs (issue 11 item 6, issue 8 item 6); conventions in dynamics/spin.py ---

    def _inertia(self, inertia):
        if inertia is None:
            inertia = self.meta.get("inertia_tensor")
        if inertia is None:
            raise ValueError("`inertia` is needed (a MassModel, 3 principal moments or the (3, 3) "
                             "tensor in B): this trajectory's meta has no 'inertia_tensor'")
        return inertia

    @property
    def spin_period(self) -> np.ndarray:
        """Instantaneous spin period ``2 pi / |omega|`` (s), shape (n,)."""
        return 2.0 * np.pi / np.linalg.norm(self.omega, axis=1)

    @property
    def spin_axis_radec(self) -> np.ndarray:
        """Right ascension and declination (deg) of the angular-velocity axis in N, (n, 2)."""
        from scipy.spatial.transform import Rotation

        from .spin_series import _radec

        w_n = Rotation.from_quat(np.c_[self.q[:, 1:], self.q[:, :1]]).apply(np.array(self.omega))
        return np.column_stack(_radec(w_n))

    def spin_history(self, inertia=None, *, orbit_normal=None, every: int = 1):
        """Spin quantities at every ``every``-th sample as a
        :class:`~flybyinv.dynamics.spin_series.SpinSeries`: spin period, spin axis RA/Dec,
        angular momentum in N, rotational energy, E/E0 (E0 = |L|^2 / (2 Ic)), nutation angle,
        obliquity to the orbit normal (``orbit_normal`` in N, default the osculating geocentric
        ``r_c × v_c``), and the osculating torque-free P_phi, P_psi and L pole.

        ``inertia``: a MassModel, 3 principal moments or the (3, 3) tensor in B; default
        ``meta["inertia_tensor"]``.
        """
        from .spin_series import spin_series

        if isinstance(every, bool) or not isinstance(every, (int, np.integer)) or every < 1:
            raise ValueError(f"`every` must be an integer >= 1, got {every!r}")
        s = slice(None, None, int(every))
        return spin_series(self.t[s], self.q[s], self.omega[s], self._inertia(inertia),
                           self.r_c[s], self.v_c[s], orbit_normal)

    def angular_momentum(self, inertia=None) -> np.ndarray:
        """Rotational angular momentum ``L = R(q) I omega`` in N, (n, 3) (inertia unit x rad/s)."""
        return np.array(self.spin_history(inertia).angular_momentum)

    def rotational_energy(self, inertia=None) -> np.ndarray:
        """Rotational kinetic energy ``0.5 omega . I omega``, (n,) (inertia unit x rad^2/s^2)."""
        return np.array(self.spin_history(inertia).rotational_energy)

    def energy_ratio(self, inertia=None) -> np.ndarray:
        """E/E0 with E0 = |L|^2 / (2 Ic), (n,): 1 for principal-axis rotation, < Ic/Ib in SAM."""
        return np.array(self.spin_history(inertia).energy_ratio)

    def nutation_angle(self, inertia=None) -> np.ndarray:
        """Angle between L and the short (max-moment) principal axis (deg), (n,)."""
        return np.array(self.spin_history(inertia).nutation)

    def obliquity(self, inertia=None, orbit_normal=None) -> np.ndarray:
        """Angle (deg) between L and the orbit normal, (n,); see :meth:`spin_history`."""
        return np.array(self.spin_history(inertia, orbit_normal=orbit_normal).obliquity)

    def spin_change(self, before, after, inertia=None, *, every: int = 1) -> dict:
        """Pre- and post-encounter osculating P_phi, P_psi, E/E0 and L pole, and their change;
        ``before`` / ``after`` are ``(t_start, t_end)`` windows (s); see
        :func:`~flybyinv.dynamics.spin_series.spin_change`."""
        from .spin_series import spin_change

        return spin_change(self.spin_history(inertia, every=every), before, after)
