"""Lightcurve photometry (issue 17, item 3): the facet kernel against closed forms of the sphere
and the ellipsoid, the model's geometry against an independent one written with astropy, its
partials against central differences, and what the convex assumption costs on the built-in
non-convex shape.

Tolerances, and why:

* closed forms, <= 1e-6 mag: a polyhedron inscribed in a sphere or ellipsoid is darker by
  ~(spacing)^2 (3e-5 relative at 200 x 200); on meshes whose meridians hold the lune's edges
  (:func:`photometry_closed_forms.lune_mesh`) that error is a smooth series in the spacing, and
  Richardson extrapolation from two meshes (spacings h and h/2) leaves <= 6e-8 mag (measured);
* the facet sum of a polyhedron is its exact brightness (flat facets are wholly lit or not on a
  convex body): checked to 1e-12 against a plain loop on a cube;
* the package's own ellipsoid mesh (icosphere level 4, 5120 facets) is within 2 mmag of the
  closed form (measured 1.3 mmag at zero phase): the model error a fit of 0.01 mag data carries
  when its shape is that mesh and the body that ellipsoid;
* the model's magnitudes against astropy's Sun (its built-in ephemeris, not DE421) and station
  positions, <= 1e-6 mag (the two solar ephemerides differ by ~1e-8 of the direction);
* partials, 1e-6 relative to the largest (differences of 1e-6 rad and 30 m; the magnitude is
  smooth except where a facet crosses the terminator or limb, a kink of relative size ~1/m).
"""

from dataclasses import replace

import astropy.units as u
import measured_truth as T
import numpy as np
import photometry_closed_forms as CF
import pytest
from astropy.coordinates import EarthLocation, get_body_barycentric
from astropy.time import Time
from scipy.spatial.transform import Rotation

from flybyinv.body.builtin import apophis_like
from flybyinv.body.shapes import Ellipsoid
from flybyinv.core.observe.occlusion import lit_and_visible
from flybyinv.core.observe.photometry import facet_geometry, scattered_area
from flybyinv.errors import ObservationFileError
from flybyinv.observe.measurements import Photometry, ReferenceState, measurement_model
from flybyinv.observe.measurements.observatories import BUILTIN
from flybyinv.observe.measurements.scattering import ScatteringLaw, facets_of
from flybyinv.observe.model import ObservationModel
from flybyinv.observe.stations import offline_iers

NOMASK = np.zeros((0, 0), dtype=np.uint8)
AXES = (221.934, 153.121, 144.573)
MAG_PER_REL = 2.5 / np.log(10.0)


def _brightness(vertices, faces, o, s, c):
    n, A, _ = facet_geometry(vertices, faces)
    L, _, _ = scattered_area(n, A, np.atleast_2d(s), np.atleast_2d(o), c, NOMASK)
    return L[0]


def _geometry(alpha, seed):
    rng = np.random.default_rng(seed)
    o = rng.normal(size=3)
    o /= np.linalg.norm(o)
    p = rng.normal(size=3)
    p -= (p @ o) * o
    p /= np.linalg.norm(p)
    return o, np.cos(alpha) * o + np.sin(alpha) * p


def _richardson(axes, o, s, c, n=100):
    """Brightness of the lune-aligned meshes at n and 2n, extrapolated (module docstring)."""
    out = []
    for k in (n, 2 * n):
        V, F = CF.lune_mesh(axes, o, s, k)
        out.append(_brightness(V, F, o, s, c))
    return (4.0 * out[1] - out[0]) / 3.0, out[1]


@pytest.mark.parametrize("alpha", [0.0, 0.3, 1.0, 2.0, 2.8])
def test_sphere_phase_functions_match_their_closed_forms(alpha):
    o, s = _geometry(alpha, 1)
    radius = 170.0
    ls, ls_fine = _richardson((radius,) * 3, o, s, 0.0)
    both, both_fine = _richardson((radius,) * 3, o, s, 1.0)
    lam, lam_fine = both - ls, both_fine - ls_fine
    ref_ls, ref_lam = CF.ls_sphere(alpha, radius), CF.lambert_sphere(alpha, radius)
    assert abs(MAG_PER_REL * (ls / ref_ls - 1.0)) <= 1e-6
    assert abs(MAG_PER_REL * (lam / ref_lam - 1.0)) <= 1e-6
    # the unextrapolated 200 x 200 mesh is darker by its spacing squared, as stated
    h = np.pi / 200
    for fine, ref in ((ls_fine, ref_ls), (lam_fine, ref_lam)):
        assert -0.5 * h ** 2 <= fine / ref - 1.0 < 0.0


@pytest.mark.parametrize("alpha", [0.0, 0.4, 1.3, 2.4])
def test_ellipsoid_brightness_matches_closed_form_and_quadrature(alpha):
    o, s = _geometry(alpha, 7)
    ls, _ = _richardson(AXES, o, s, 0.0)
    both, _ = _richardson(AXES, o, s, 1.0)
    assert abs(MAG_PER_REL * (ls / CF.ls_ellipsoid(AXES, o, s) - 1.0)) <= 1e-6
    assert abs(MAG_PER_REL * ((both - ls) / CF.lambert_ellipsoid(AXES, o, s) - 1.0)) <= 1e-6
    if alpha == 0.0:  # zero phase: half the projected area, (pi/2) abc |A^-1 u|
        half_area = np.pi / 2 * np.prod(AXES) * np.linalg.norm(o / np.asarray(AXES))
        assert CF.ls_ellipsoid(AXES, o, s) == pytest.approx(half_area, rel=1e-13)


def test_facet_sum_is_the_polyhedrons_exact_brightness():
    """A cube (two triangles a face), any geometry: the kernel's sum equals a plain loop over the
    faces with mu, mu0 > 0, and the gradient equals the loop's derivative."""
    V = np.array([[x, y, z] for x in (-1, 1) for y in (-2, 2) for z in (-0.5, 0.5)], float)
    faces = []
    for axis in range(3):
        for sign in (-1, 1):
            quad = [i for i, v in enumerate(V) if v[axis] * sign > 0]
            c = V[quad].mean(axis=0)
            e = [a for a in range(3) if a != axis]
            ang = np.arctan2(V[quad][:, e[1]] - c[e[1]], V[quad][:, e[0]] - c[e[0]])
            ring = [quad[k] for k in np.argsort(ang)]
            tri = [(ring[0], ring[1], ring[2]), (ring[0], ring[2], ring[3])]
            for t in tri:   # orient outward
                n = np.cross(V[t[1]] - V[t[0]], V[t[2]] - V[t[0]])
                faces.append(t if n[axis] * sign > 0 else (t[0], t[2], t[1]))
    faces = np.array(faces)
    o, s = _geometry(0.9, 3)
    c = 0.1
    total, grad_s = 0.0, np.zeros(3)
    for f in faces:
        n = np.cross(V[f[1]] - V[f[0]], V[f[2]] - V[f[0]])
        area = 0.5 * np.linalg.norm(n)
        n /= 2 * area
        mu, mu0 = n @ o, n @ s
        if mu > 0 and mu0 > 0:
            total += area * (mu * mu0 / (mu + mu0) + c * mu * mu0)
            grad_s += area * (mu ** 2 / (mu + mu0) ** 2 + c * mu) * n
    n_, A_, _ = facet_geometry(V, faces)
    L, g_s, _ = scattered_area(n_, A_, s[None], o[None], c, NOMASK)
    assert L[0] == pytest.approx(total, rel=1e-13)
    assert np.allclose(g_s[0], grad_s, rtol=1e-12, atol=1e-14)


def test_the_package_ellipsoid_mesh_is_within_2_mmag():
    sh = Ellipsoid(*AXES)
    fac = facets_of(sh)
    assert fac.convex and fac.areas.size == 5120
    worst = 0.0
    for alpha in (0.0, 0.5, 1.2):
        for seed in range(4):
            o, s = _geometry(alpha, seed)
            L, _, _ = scattered_area(fac.normals, fac.areas, s[None], o[None], 0.1, NOMASK)
            ref = CF.ls_ellipsoid(AXES, o, s) + 0.1 * CF.lambert_ellipsoid(AXES, o, s)
            worst = max(worst, abs(MAG_PER_REL * np.log(L[0] / ref)))
    assert 1e-4 < worst <= 2e-3


# -- the measurement model -----------------------------------------------------------------------
@pytest.fixture(scope="module")
def lightcurve():
    """Magnitudes from La Palma (950) and Maunakea (568) of the Kepler truth's body, an
    ellipsoid with a phase function, at 37 times."""
    tr = T.trajectory(86400.0, 600.0)
    k = np.arange(0, 144, 4)
    t = tr.t[k]
    model = ObservationModel.from_trajectory_meta(tr.meta)
    law = ScatteringLaw(lambert_weight=0.1, phase_a0=0.4, phase_d_rad=0.15,
                        phase_k_per_rad=-0.2)
    # an attitude that tumbles in all three axes
    q = Rotation.from_rotvec(np.outer(t, [2e-4, -1e-4, 3e-4])).as_quat(scalar_first=True)
    r = T.reference_point(t)
    station = np.where(np.arange(t.size) % 2, "950", "568")
    ph = Photometry(t=t, station=station, magnitude=np.zeros(t.size), sigma_mag=0.01,
                    model=model, shape=Ellipsoid(*AXES), scattering=law)
    return ph, ReferenceState(t, r, np.zeros_like(r), q), law


def test_magnitudes_match_an_independent_geometry(lightcurve):
    """Sun from astropy's built-in ephemeris, observer from astropy at t + Delta/c, the facet
    sum as a numpy loop, then m = m0 - 2.5 log10(f L) + 5 log10(r_sun Delta / au^2)."""
    ph, state, law = lightcurve
    m = measurement_model(ph).predict(state)[:, 0]
    fac = facets_of(ph.shape)
    ep = Time(T.EPOCH, scale="tdb")
    au = 149597870700.0
    for k in range(0, len(ph), 3):
        st = BUILTIN[ph.station[k]]
        loc = EarthLocation.from_geodetic(st.longitude_deg * u.deg, st.latitude_deg * u.deg,
                                          st.height_m * u.m)
        when = ep + ph.t[k] * u.s
        with offline_iers():
            sun = (get_body_barycentric("sun", when) - get_body_barycentric("earth", when)
                   ).xyz.to_value(u.m)
            R0 = loc.get_gcrs(when).cartesian.xyz.to_value(u.m)
            tau = np.linalg.norm(R0 - state.r[k]) / 299792458.0
            R = loc.get_gcrs(when + tau * u.s).cartesian.xyz.to_value(u.m)
        s_n, o_n = sun - state.r[k], R - state.r[k]
        d_s, d_o = np.linalg.norm(s_n), np.linalg.norm(o_n)
        rot = Rotation.from_quat(state.q[k], scalar_first=True)
        s_b, o_b = rot.inv().apply(s_n / d_s), rot.inv().apply(o_n / d_o)
        mu0, mu = fac.normals @ s_b, fac.normals @ o_b
        lit = (mu > 0) & (mu0 > 0)
        L = np.sum(fac.areas[lit] * (mu[lit] * mu0[lit] / (mu[lit] + mu0[lit])
                                     + 0.1 * mu[lit] * mu0[lit]))
        alpha = np.arccos(s_n @ o_n / (d_s * d_o))
        f = 1 + 0.4 * np.exp(-alpha / 0.15) - 0.2 * alpha
        expect = law.zero_point_mag - 2.5 * np.log10(f * L) + 5 * np.log10(d_s * d_o / au ** 2)
        assert m[k] == pytest.approx(expect, abs=1e-6)


def test_partials_match_central_differences(lightcurve):
    ph, state, _ = lightcurve
    model = measurement_model(ph)
    P = model.partials(state)

    def at(r=state.r, q=state.q):
        return model.predict(ReferenceState(state.t, r, state.v, q))[:, 0]

    h = 1e-6
    num = np.zeros((len(ph), 3))
    rot = Rotation.from_quat(state.q, scalar_first=True)
    for i in range(3):
        d = np.zeros(3)
        d[i] = h
        qp = (rot * Rotation.from_rotvec(d)).as_quat(scalar_first=True)
        qm = (rot * Rotation.from_rotvec(-d)).as_quat(scalar_first=True)
        num[:, i] = (at(q=qp) - at(q=qm)) / (2 * h)
    scale = np.abs(num).max()
    assert scale > 0.05   # mag/rad: the attitude matters
    assert np.max(np.abs(P["phi"][:, 0] - num)) <= 1e-6 * scale
    h = 30.0
    for i in range(3):
        d = np.zeros(3)
        d[i] = h
        num[:, i] = (at(r=state.r + d) - at(r=state.r - d)) / (2 * h)
    assert np.max(np.abs(P["r"][:, 0] - num)) <= 1e-6 * np.abs(num).max()
    assert not np.any(P["v"])


def test_relative_photometry_whitens_out_a_nightly_zero_point(lightcurve):
    """A zero point common to a night's magnitudes costs only (offset / sigma_session)^2 in
    chi-square (the block covariance sigma^2 I + sigma_session^2 1 1^T), against
    n (offset / sigma)^2 for absolute photometry."""
    ph, state, _ = lightcurve
    clean = measurement_model(ph).predict(state)[:, 0]
    night = np.where(ph.station == "950", 1, 2)
    rel = replace(ph, magnitude=clean + np.where(night == 1, 0.3, -0.2), session=night,
                  sigma_session_mag=10.0)
    w = rel.whitener().apply(rel.residuals(clean[:, None]))
    assert np.sum(w ** 2) == pytest.approx((0.3 ** 2 + 0.2 ** 2) / 10.0 ** 2, rel=1e-4)
    absolute = ph.with_values(rel.magnitude)
    w_abs = absolute.whitener().apply(absolute.residuals(clean[:, None]))
    assert np.sum(w_abs ** 2) > 1e4


def test_a_model_needs_the_shape(lightcurve):
    ph, _, _ = lightcurve
    with pytest.raises(ObservationFileError, match="needs the shape"):
        measurement_model(replace(ph, shape=None))


# -- non-convex shapes ---------------------------------------------------------------------------
def test_ray_test_agrees_with_the_normals_on_a_convex_mesh():
    fac = facets_of(Ellipsoid(*AXES))
    rng = np.random.default_rng(2)
    s = rng.normal(size=(20, 3))
    o = rng.normal(size=(20, 3))
    s /= np.linalg.norm(s, axis=1, keepdims=True)
    o /= np.linalg.norm(o, axis=1, keepdims=True)
    mask = lit_and_visible(fac.triangles, fac.normals, fac.centroids, s, o).astype(bool)
    assert np.array_equal(mask, (s @ fac.normals.T > 0) & (o @ fac.normals.T > 0))


def test_ray_test_finds_a_shadow_cast_by_a_lobe():
    """Two unit cubes side by side along x, a gap of 1 between them, the Sun along +x at a slight
    tilt: the second cube's -x face is shaded by the first, its +x face is lit."""
    def cube(x0):
        V = np.array([[x0 + x, y, z] for x in (0, 1) for y in (0, 1) for z in (0, 1)], float)
        F = [(0, 2, 3), (0, 3, 1), (4, 5, 7), (4, 7, 6), (0, 1, 5), (0, 5, 4), (2, 6, 7),
             (2, 7, 3), (0, 4, 6), (0, 6, 2), (1, 3, 7), (1, 7, 5)]
        return V, np.array(F)
    Va, Fa = cube(0.0)
    Vb, Fb = cube(2.0)
    V, F = np.vstack([Va, Vb]), np.vstack([Fa, Fb + 8])
    n, _, c = facet_geometry(V, F)
    centre = np.where(c[:, :1] < 1.5, [0.5, 0.5, 0.5], [2.5, 0.5, 0.5])
    inward = np.einsum("ij,ij->i", n, c - centre) < 0
    F[inward] = F[inward][:, ::-1]                                        # orient outward
    n, _, c = facet_geometry(V, F)
    d = np.array([-1.0, 0.05, 0.03])
    d /= np.linalg.norm(d)
    mask = lit_and_visible(np.ascontiguousarray(V[F]), n, c, d[None], d[None])[0]
    facing = n @ d > 0
    shaded = facing & (mask == 0)
    assert np.all(shaded == (facing & (c[:, 0] > 1.5) & (n[:, 0] < -0.5)))
    assert shaded.sum() == 2


def test_convex_assumption_costs_tenths_of_a_magnitude_on_the_builtin_shape():
    """On the apophis-like (bilobed) shape the "auto" rule ray-tests; ignoring the self-shadowing
    changes the magnitude by 0.02-0.1 mag RMS (measured over 1000 random geometries: 0.02 at
    phase < 30 deg, 0.07 at 90-120 deg, 0.1 at 120-150 deg, up to 0.47 mag): far above 0.01 mag
    photometry, so a non-convex shape needs the ray test."""
    fac = facets_of(apophis_like())
    assert not fac.convex
    rng = np.random.default_rng(0)
    s = rng.normal(size=(60, 3))
    o = rng.normal(size=(60, 3))
    s /= np.linalg.norm(s, axis=1, keepdims=True)
    o /= np.linalg.norm(o, axis=1, keepdims=True)
    keep = np.einsum("ij,ij->i", s, o) > np.cos(np.radians(120))
    s, o = np.ascontiguousarray(s[keep]), np.ascontiguousarray(o[keep])
    mask = lit_and_visible(fac.triangles, fac.normals, fac.centroids, s, o)
    L_convex, _, _ = scattered_area(fac.normals, fac.areas, s, o, 0.1, NOMASK)
    L_rays, _, _ = scattered_area(fac.normals, fac.areas, s, o, 0.1, mask)
    dm = 2.5 * np.log10(L_convex / L_rays)
    assert np.all(dm >= 0)
    assert 0.01 < np.sqrt(np.mean(dm ** 2)) < 0.2


# -- simulation and files ------------------------------------------------------------------------
def test_simulated_lightcurve_reads_back_from_its_ecsv(tmp_path):
    """A night-time track from La Palma and Maunakea on the Kepler truth: the ECSV holds the
    record, the geometry columns, and reads back to the same value (bit for bit); a negative
    sigma is a one-line error naming the row."""
    from astropy.table import Table

    from flybyinv.observe.measurements.ecsv import read_lightcurve, write_lightcurve
    from flybyinv.observe.measurements.simulate import MeasurementTrack, observe_measurements
    from flybyinv.observe.noise import InstrumentNoise

    tr = T.trajectory(86400.0, 300.0)
    track = MeasurementTrack("lc", "photometry", 600.0, ("950", "568"),
                             noise=InstrumentNoise(mag=0.01, night_mag=0.05))
    ph = observe_measurements(tr, T.C, [track], rng=3, shape=Ellipsoid(*AXES))["lc"][0]
    assert len(ph) > 10 and ph.sigma_session_mag == 0.05 and np.all(ph.session > 0)
    k = np.asarray(ph.meta["attitude_samples"])
    r, _ = T.true_state(ph.t)
    path = tmp_path / "lc.ecsv"
    write_lightcurve(path, ph, positions=r)
    back = read_lightcurve(path, shape=Ellipsoid(*AXES))
    for name in ("t", "station", "magnitude", "sigma_mag", "session"):
        assert np.array_equal(getattr(back, name), getattr(ph, name)), name
    assert back.scattering == ph.scattering and back.model.to_meta() == ph.model.to_meta()
    assert back.meta["shape_differs"] is False and np.array_equal(k, back.meta[
        "attitude_samples"])
    table = Table.read(path, format="ascii.ecsv")
    state = ReferenceState(ph.t, r, np.zeros_like(r), tr.q[k])
    alpha = measurement_model(ph).phase_angle(state)
    assert np.allclose(table["phase_angle"], np.degrees(alpha), rtol=0, atol=1e-12)
    assert table["time_utc"][0].endswith("Z") and str(table["delta"].unit) == "AU"
    text = path.read_text().splitlines()
    header = next(i for i, line in enumerate(text) if not line.startswith("#"))
    cells = text[header + 2].split(" ")
    cells[4] = "-0.01"
    text[header + 2] = " ".join(cells)
    path.write_text("\n".join(text) + "\n")
    with pytest.raises(ObservationFileError, match="row 2: `sigma_mag` is negative"):
        read_lightcurve(path)
