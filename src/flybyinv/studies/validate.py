"""The README's validation table, measured: each row a closed-form or cross-model check.

:func:`validate` runs every row and returns :class:`ValidationRow` values; :func:`validation_markdown`
prints them as the README table (which is this output pasted). Each row carries, besides the
measured figures, the *physics bound* the figure must respect (what a correct implementation
guarantees, with the reason), so a test can assert both that the README quotes what the code
measures and that the code is right.

Rows (paper equation numbers in brackets):

* ``cloud-inertia``: uniform tri-axial ellipsoid (Table 2: 120 x 250 x 170 m) filled with a
  regular lattice of ~20,000 (and optionally 10^6) mass points [Sec. 2.3]; largest relative error
  of the diagonal inertia against ``M(b^2+c^2)/5`` etc. A lattice of spacing h misplaces mass in a
  surface layer of thickness ~h, so the error scales like h/L ~ N^(-1/3) (bound: 1e-2 at 2e4
  points, 1.5e-3 at 1e6).
* ``polyhedron``: exact polyhedron (signed-tetrahedron) integration of the built-in Apophis-like
  mesh against trimesh's independent mass properties (volume, centre of mass, inertia tensor
  about it), largest relative difference (the centre of mass relative to the mesh's extent). Both
  are exact up to rounding on ~1e4 facets: bound 1e-12.
* ``direct-vs-moments``: the paper's point-cloud direct sum [Eqs. 1-2] against the degree-4
  inertia-integral expansion at 201 states along the paper's flyby (1e5 s through perigee at
  3.8e7 m) for an asymmetric cloud with every moment degree present. The first neglected term is
  degree 5, ~(d/r)^3 ~ 3e-16 relative at perigee, so both differences are rounding: bound 1e-14
  (a degree-3 model is 4e-11 off).
* ``torque-free``: the body with gm = 0 integrated by DOP853 (rtol 1e-14) for 1e5 s; relative
  drift of the energy and of |L| (inertial), and max ||q| - 1|. Bound: accumulated rounding over
  ~1e3 steps, 1e-13.
* ``kepler``: degree-0 gravity (a point mass) against the analytic Kepler propagation over 1e5 s
  through perigee; max position difference. Bound: rtol 1e-14 of ~5e8 m accumulated over the arc,
  1e-4 m.
* ``inversion``: the paper's estimators (Euler residual + PSO, Kepler fit + PSO) on noise-free
  observations of the rubble-pile Apophis case, paper window (0-40,000 s), at the sizes of
  ``flybyinv reproduce`` (8000 points, 1000 PSO iterations); largest ratio error and offset
  error. Bound: the paper's Table 3 statement, ratios < 1e-5 relative and offsets < 1e-4 m.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np

from .. import GM_EARTH

TABLE2_ELLIPSOID = (120.0, 250.0, 170.0)
"""Semi-axes (m) of the paper's test ellipsoid (Table 2)."""
M_APOPHIS = 4.6e10
"""Apophis mass (kg), Table 2."""


@dataclass(frozen=True)
class ValidationRow:
    """One measured row: ``values[name]`` (measured) must stay below ``bounds[name]``.

    ``check`` is the README's text for the row, ``fmt`` formats the values into its result cell.
    """

    key: str
    check: str
    values: dict
    bounds: dict
    fmt: str
    seconds: float
    bound_unit: str = "relative"

    @property
    def result(self) -> str:
        return self.fmt.format(**{k: _short(v) for k, v in self.values.items()})

    @property
    def passed(self) -> bool:
        return all(self.values[k] <= self.bounds[k] for k in self.bounds)


def _short(x: float) -> str:
    return "0" if x == 0 else f"{x:.1e}".replace("e-0", "e-").replace("e+0", "e")


def _asymmetric_cloud():
    """Grid cloud of the Table 2 ellipsoid, tilted, offset and with a heavier +x side, so that
    every degree of the mass-moment expansion is present (no term vanishes by symmetry)."""
    from ..body.mass_model import MassModel

    a, b, c = TABLE2_ELLIPSOID
    spacing = 14.0
    g = np.arange(-b, b + spacing, spacing) + spacing / 2
    P = np.stack(np.meshgrid(g, g, g, indexing="ij"), axis=-1).reshape(-1, 3)
    P = P[(P[:, 0] / a) ** 2 + (P[:, 1] / b) ** 2 + (P[:, 2] / c) ** 2 <= 1]
    m = 1.0 + 0.15 * P[:, 0] / a
    from scipy.spatial.transform import Rotation

    P = Rotation.from_euler("zx", [0.1, 0.1]).apply(P) + np.array([3.0, -2.0, 1.0])
    return MassModel(P, M_APOPHIS * m / m.sum(), name="validation-ellipsoid")


def _paper_initial():
    from ..dynamics import InitialState, flyby_initial_orbit

    r0, v0 = flyby_initial_orbit(5.2504e8, 5029.0, 3.8e7)  # Table 2, Sec. 2.1
    axis = np.array([0.3, 0.2, 0.93])
    q0 = np.array([0.9, 0.1, -0.3, 0.2])
    return InitialState(r0, v0, q0 / np.linalg.norm(q0), 5.82e-5 * axis / np.linalg.norm(axis))


def cloud_inertia(large: bool = False) -> ValidationRow:
    """Lattice cloud of a uniform ellipsoid vs the closed-form inertia (paper Sec. 2.3)."""
    from ..body import Ellipsoid, build_body

    t0 = time.perf_counter()
    shape = Ellipsoid(*TABLE2_ELLIPSOID)
    exact = np.diag(shape.exact_inertia(M_APOPHIS))

    def err(n):
        # the lattice's own sums (uniform bodies otherwise carry the exact solid's moments)
        body = build_body(shape, n_points=n, total_mass=M_APOPHIS, moments="cloud")
        return float(np.max(np.abs(np.diag(body.inertia_tensor) / exact - 1.0)))

    values, bounds = {"e20k": err(20_000)}, {"e20k": 1e-2}
    fmt = "{e20k} relative"
    if large:
        values["e1M"] = err(1_000_000)
        bounds["e1M"] = 1.5e-3
        fmt += " ({e1M} at 10⁶)"
    return ValidationRow("cloud-inertia", "uniform ellipsoid cloud inertia vs `M(b²+c²)/5` at "
                         "20,000 points" + (" and 10⁶" if large else ""), values, bounds, fmt,
                         time.perf_counter() - t0)


def polyhedron() -> ValidationRow:
    """Exact polyhedron mass properties vs trimesh's on the built-in shape (uniform density)."""
    import trimesh

    from ..body import apophis_like, polyhedron_mass_properties

    t0 = time.perf_counter()
    shape = apophis_like()
    mesh = trimesh.Trimesh(shape.vertices, shape.faces, process=False)
    ours = polyhedron_mass_properties(shape.vertices, shape.faces, density=1.0)
    ref = mesh.mass_properties  # density 1: mass = volume
    inertia_ref = np.asarray(ref["inertia"])
    values = {
        "volume": abs(ours.volume / ref["volume"] - 1.0),
        "com": float(np.max(np.abs(ours.com_offset - ref["center_mass"])))
        / float(np.max(shape.extents)),
        "inertia": float(np.max(np.abs(ours.inertia_tensor - inertia_ref)))
        / float(np.max(np.abs(inertia_ref)))}
    return ValidationRow("polyhedron", "exact polyhedron mass properties of the built-in shape vs "
                         "trimesh (volume, centre of mass, inertia)", values,
                         {"volume": 1e-12, "com": 1e-12, "inertia": 1e-12},
                         "{volume}, {com}, {inertia} relative", time.perf_counter() - t0)


def direct_vs_moments() -> ValidationRow:
    """Direct sum (Eqs. 1-2) vs degree-4 mass moments at 201 states along the paper's flyby."""
    from ..dynamics import (
        DOP853,
        DirectSumGravity,
        MassMomentGravity,
        gravity_force_torque,
        propagate,
    )

    t0 = time.perf_counter()
    body = _asymmetric_cloud()
    tr = propagate(body, _paper_initial(), 1e5, integrator=DOP853(rtol=1e-13), output_step=500.0)
    F1, t1 = gravity_force_torque(body, tr.r_c, tr.q, gravity=MassMomentGravity(4), gm=GM_EARTH)
    F2, t2 = gravity_force_torque(body, tr.r_c, tr.q, gravity=DirectSumGravity(), gm=GM_EARTH)
    wf = float((np.linalg.norm(F1 - F2, axis=1) / np.linalg.norm(F2, axis=1)).max())
    wt = float((np.linalg.norm(t1 - t2, axis=1) / np.linalg.norm(t2, axis=1)).max())
    return ValidationRow("direct-vs-moments", "direct sum vs degree-4 mass moments along the "
                         "paper's flyby", {"force": wf, "torque": wt},
                         {"force": 1e-14, "torque": 1e-14},
                         "force {force}, torque {torque} relative", time.perf_counter() - t0)


def torque_free() -> ValidationRow:
    """Energy, |L| and |q| over 1e5 s of torque-free rotation (DOP853, rtol 1e-14)."""
    from ..dynamics import DOP853, InitialState, propagate, rotation_matrices

    t0 = time.perf_counter()
    body = _asymmetric_cloud()
    ini0 = _paper_initial()
    ini = InitialState([1e8, 0, 0], [0, 0, 0], ini0.q, ini0.omega)
    tr = propagate(body, ini, 1e5, gm=0.0, integrator=DOP853(rtol=1e-14), output_step=100.0)
    I = np.array(body.inertia_tensor)
    Iw = tr.omega @ I
    energy = 0.5 * np.einsum("ij,ij->i", tr.omega, Iw)
    L_n = np.einsum("nij,nj->ni", rotation_matrices(tr.q), Iw)
    values = {"energy": float(np.abs(energy / energy[0] - 1).max()),
              "L": float(np.abs(np.linalg.norm(L_n, axis=1) / np.linalg.norm(L_n[0]) - 1).max()),
              "q": float(np.abs(np.linalg.norm(tr.q, axis=1) - 1).max())}
    return ValidationRow("torque-free", "torque-free body, 1e5 s, DOP853", values,
                         dict.fromkeys(values, 1e-13), "energy {energy}, \\|L\\| {L}, "
                         "\\|q\\|−1 {q}", time.perf_counter() - t0)


def kepler() -> ValidationRow:
    """Degree-0 gravity vs the analytic Kepler orbit over 1e5 s through perigee."""
    from ..dynamics import DOP853, MassMomentGravity, propagate, two_body_states

    t0 = time.perf_counter()
    body = _asymmetric_cloud()
    ini = _paper_initial()
    tr = propagate(body, ini, 1e5, gravity=MassMomentGravity(0), integrator=DOP853(rtol=1e-14),
                   output_step=500.0)
    r, _ = two_body_states(ini.r_c, ini.v_c, tr.t - tr.t[0], GM_EARTH)
    err = float(np.linalg.norm(tr.r_c - r, axis=1).max())
    return ValidationRow("kepler", "point mass vs analytic Kepler, 1e5 s through perigee",
                         {"dr": err}, {"dr": 1e-4}, "{dr} m", time.perf_counter() - t0, "m")


def inversion(n_points: int = 8000, max_iter: int = 1000, seed: int = 2029) -> ValidationRow:
    """The paper's estimators, noise-free, paper window, rubble-pile Apophis (Table 3)."""
    from ..body.mass_model import ratio_errors
    from ..invert import invert_com_offset, invert_inertia
    from ..scenarios import load_scenario, simulate

    t0 = time.perf_counter()
    s = load_scenario("paper-apophis-rubble-pile").replace(
        body={"n_points": n_points}, propagation={"duration": 40_000.0},
        observation={"window": [0.0, 40_000.0], "noise": "none"})
    sim = simulate(s)
    pso = {"max_iter": max_iter, "n_particles": 50}
    est = invert_inertia(sim.observations, method="paper-pso", window=(0.0, 40_000.0),
                         truth=sim.body, rng=seed, **pso)
    com = invert_com_offset(sim.observations, bounds=sim.body, inertia=est, method="paper-pso",
                            window=(0.0, 40_000.0), truth=sim.body, rng=seed + 1, **pso)
    values = {"ratios": float(np.max(np.abs(ratio_errors(est.x, est.truth)[0]))),
              "offsets": float(np.max(np.abs(com.errors)))}
    return ValidationRow("inversion", "paper's inversion, noise-free, paper's window, rubble-pile "
                         f"Apophis ({n_points} points, {max_iter} PSO iterations)", values,
                         {"ratios": 1e-5, "offsets": 1e-4},
                         "ratios {ratios} relative, offsets {offsets} m",
                         time.perf_counter() - t0, "relative, m")


CHECKS = {"cloud-inertia": cloud_inertia, "polyhedron": polyhedron,
          "direct-vs-moments": direct_vs_moments,
          "torque-free": torque_free, "kepler": kepler, "inversion": inversion}
"""Row key -> function measuring it, in README order."""


def validate(rows=None, *, large: bool = False, progress: bool = False) -> list[ValidationRow]:
    """Measure the rows named in ``rows`` (default all, in :data:`CHECKS` order).

    ``large`` adds the 10^6-point cloud to ``cloud-inertia`` (about a minute)."""
    from ..errors import FlybyinvError

    names = list(CHECKS) if rows is None else list(rows)
    unknown = [n for n in names if n not in CHECKS]
    if unknown:
        raise FlybyinvError(f"unknown validation row(s) {unknown}; known: {list(CHECKS)}")
    out = []
    for name in names:
        if progress:
            print(f"measuring {name} ...", flush=True)
        out.append(CHECKS[name](large=large) if name == "cloud-inertia" else CHECKS[name]())
    return out


def validation_markdown(rows: list[ValidationRow]) -> str:
    """The README's validation table: ``| check | result |`` plus each row's bound."""
    lines = ["| check | result | must be below (why: `flybyinv.studies.validate`) |",
             "|---|---|---|"]
    for r in rows:
        bound = ", ".join(_short(v) for v in r.bounds.values())
        lines.append(f"| {r.check} | {r.result} | {bound} {r.bound_unit} |")
    return "\n".join(lines) + "\n"
