"""Kernels of the inverse problems (paper Sec. 2.4) on plain float64 arrays in SI units.

``euler``: the Euler-equation residual (Eq. 12) as a design matrix linear in the six inertia
components, and its naive per-sample evaluation over a swarm. ``kepler_fit``: the centre-of-mass
Kepler-fit cost (Eqs. 13–16) over a swarm, with warm-started universal-variable Kepler solves.
"""
