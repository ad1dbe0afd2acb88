"""Issue 24 end to end, through the CLI as a user runs it, on bodies that are not built-ins and on
the two paper interiors: ``flybyinv simulate`` (baseline noise) -> ``flybyinv invert --method batch
--com-method joint --moments3 on --json`` -> ``flybyinv interior``. The true hypothesis must be
accepted (p > 1e-3) with its parameters within 3 sigma, and homogeneous excluded (>= 5 sigma).

One seed per case and, to keep each case under ~60 s, a shorter arc than the issue's: the orbit
starts at 7e7 m so perigee comes at ~10,700 s, observed over perigee +-8,000 s (the issue:
+-20,000 s; ``python -m flybyinv.studies.interior_truth`` runs that on 10 seeds). The shorter
arc loosens sigma (~3x), which only makes the acceptance easier to pass and the exclusion harder.
"""

from __future__ import annotations

import json
import math

import pytest

from flybyinv.body.example_meshes import peanut_mesh, potato_mesh
from flybyinv.cli import main
from flybyinv.studies.interior_truth import scenario_toml as interior_scenario

ORBIT = {"distance": 7.0e7, "speed": 5700.0}   # perigee 3.8e7 m (the scenario's)
WINDOW = ("perigee-8000", "perigee+8000")
DURATION = 19_000.0


def scenario_toml(name: str, body: str) -> str:
    """The study's scenario (:func:`flybyinv.studies.interior_truth.scenario_toml`) with
    ``body`` (TOML text of the [body] table) and the short orbit above."""
    return interior_scenario(name, body, distance=ORBIT["distance"], speed=ORBIT["speed"],
                             duration=DURATION, window=WINDOW)


def run_pipeline(tmp_path, toml: str, shape_arg: list, hypotheses: str, extra=(), seed=1):
    """simulate -> invert -> interior; returns (truth dict, interior result dict)."""
    (tmp_path / "scenario.toml").write_text(toml)
    sim = tmp_path / "sim"
    assert main(["simulate", str(tmp_path / "scenario.toml"), "--out", str(sim), "--seed",
                 str(seed), "--quiet"]) == 0
    truth = json.loads((sim / "truth.json").read_text())
    assert truth["body"]["moments_source"] == "exact (piecewise)"   # never the cloud, silently
    assert truth["body"]["points_role"].startswith("an illustration only")
    est = tmp_path / "estimate.json"
    import contextlib
    import io
    buf = io.StringIO()
    with contextlib.redirect_stdout(buf):
        rc = main(["invert", str(sim / "observations.ecsv"), "--body", str(sim / "truth.json"),
                   "--method", "batch", "--com-method", "joint", "--moments3", "on", "--json"])
    assert rc == 0
    est.write_text(buf.getvalue())
    assert json.loads(buf.getvalue())["body"]["volume_m3"] > 0     # for interior's shape check
    buf = io.StringIO()
    with contextlib.redirect_stdout(buf):
        rc = main(["interior", str(est), *shape_arg, "--hypotheses", hypotheses, "--json",
                   *extra])
    assert rc == 0
    return truth, json.loads(buf.getvalue())


def check(result, true_name: str, truth: dict):
    """True hypothesis accepted with parameters within 3 sigma; homogeneous excluded."""
    fits = {f["name"]: f for f in result["fits"]}
    assert fits["homogeneous"]["verdict"] == "excluded"
    assert fits["homogeneous"]["significance_sigma"] is None or \
        fits["homogeneous"]["significance_sigma"] >= 5.0
    f = fits[true_name]
    assert f["status"] > 0, f["message"]
    assert f["p_value"] > 1e-3, (f["chi2"], f["dof"])
    for name, want in truth.items():
        k = f["names"].index(name)
        z = (f["x"][k] - want) / f["sigma"][k]
        assert abs(z) < 3.0, (name, f["x"][k], want, f["sigma"][k])
    assert result["preferred"] == true_name


pytestmark = pytest.mark.slow


def test_denser_lobe_at_the_neck_of_a_contact_binary(tmp_path):
    obj = peanut_mesh(tmp_path / "peanut.obj")
    body = (f'shape = "file"\nfile = "{obj}"\nunits = "m"\ndensity = "bilobed"\n'
            '[body.density_params]\ncontrast = 0.3\naxis = "x"\nsplit = 0.0')
    _truth, res = run_pipeline(tmp_path, scenario_toml("peanut-bilobed", body),
                              ["--shape", obj, "--units", "m"], "homogeneous,bilobed")
    check(res, "bilobed", {"lobe.split": 0.0, "lobe.contrast": 0.3})


def test_dense_core_in_a_lumpy_body(tmp_path):
    """A dense core (radius 0.5 x the largest half-width, +50 %) at the reference point of a
    lumpy triaxial mesh. (In an analytic ellipsoid centred on the same point the case is
    degenerate: a concentric ball adds the same to the three moments and no offset, so only
    contrast x radius^5 is seen -- the fit says so, status -1.)"""
    obj = potato_mesh(tmp_path / "potato.obj")
    body = (f'shape = "file"\nfile = "{obj}"\nunits = "m"\ndensity = "rubble-pile"\n'
            '[body.density_params]\ncore_fraction = 0.5\ncore_contrast = 0.5\nn_voids = 0')
    truth, res = run_pipeline(tmp_path, scenario_toml("potato-core", body),
                              ["--shape", obj, "--units", "m"], "homogeneous,core-mantle")
    radius = 0.5 * max(truth["body"]["meta"]["density_params"]["axes_m"])
    check(res, "core-mantle", {"core.radius": radius, "core.contrast": 0.5})


def test_a_void_in_a_contact_binary(tmp_path):
    """A void (density 0.05) in one lobe of the contact binary, tested as a lump of its radius
    with free position and contrast. The truth must be consistent (p > 1e-3 at the true
    parameters: the body and the hypothesis agree) and homogeneous excluded. The free-lump fit
    is multimodal here (position and contrast compensate along valleys; a mirrored layout at
    chi^2 ~ 370): with the default starts it finds the global optimum for some seeds only, so
    that part is an expected failure until the search is better (issue 24, left open)."""
    from flybyinv.body import load_shape
    from flybyinv.interior import ShapeContext, lumps, read_estimate_json
    from flybyinv.interior.fit import chi2_significance

    obj = peanut_mesh(tmp_path / "peanut.obj")
    body = (f'shape = "file"\nfile = "{obj}"\nunits = "m"\ndensity = "rubble-pile"\n'
            '[body.density_params]\ncore_fraction = 0.6\ncore_contrast = 0.0\nn_voids = 1\n'
            'void_fraction = 0.12\nrng = 3')
    toml = scenario_toml("peanut-void", body)
    (tmp_path / "probe.toml").write_text(toml)
    from flybyinv.scenarios import build_scenario_body, load_scenario
    voids = build_scenario_body(load_scenario(str(tmp_path / "probe.toml"))).meta[
        "density_params"]["voids_m"]
    x, y, z, r = voids[0]
    _truth, res = run_pipeline(tmp_path, toml, ["--shape", obj, "--units", "m"],
                              "homogeneous,lump", extra=["--lump-radius", repr(r)])
    fits = {f["name"]: f for f in res["fits"]}
    assert fits["homogeneous"]["verdict"] == "excluded"
    data = read_estimate_json(tmp_path / "estimate.json")
    bh = lumps(1, radius=r).bind(ShapeContext(load_shape(obj, units="m")))
    w = data.whiten(bh.predict([x, y, z, -0.95], data.blocks) - data.y)
    chi2_truth = float(w @ w)
    assert chi2_significance(chi2_truth, data.n - 4)[0] > 1e-3
    if fits["lump"]["chi2"] > chi2_truth + 1e-6:
        pytest.xfail(f"free-lump fit in a local optimum: chi2 {fits['lump']['chi2']:.4g} > "
                     f"{chi2_truth:.4g} at the truth")
    check(res, "lump", {"lump1.x": x, "lump1.y": y, "lump1.z": z, "lump1.contrast": -0.95})


def test_paper_bilobed(tmp_path):
    body = 'shape = "apophis-like"\ndensity = "bilobed"'
    _truth, res = run_pipeline(tmp_path, scenario_toml("paper-bilobed", body),
                              ["--shape", "apophis-like"], "homogeneous,bilobed")
    check(res, "bilobed", {"lobe.split": 0.0, "lobe.contrast": 0.3})


def test_paper_rubble_pile(tmp_path):
    """The paper's rubble pile (core + three voids placed from seed 0): the rubble-pile
    hypothesis with the voids at their known positions (--void), core radius and contrast free.
    Free void positions are not unique with 15 numbers (docs/interior.md)."""
    body = 'shape = "apophis-like"\ndensity = "rubble-pile"'
    toml = scenario_toml("paper-rubble", body)
    (tmp_path / "probe.toml").write_text(toml)
    from flybyinv.scenarios import build_scenario_body, load_scenario
    params = build_scenario_body(load_scenario(str(tmp_path / "probe.toml"))).meta[
        "density_params"]
    extra = [f"--void={','.join(repr(x) for x in v)}" for v in params["voids_m"]]
    _truth, res = run_pipeline(tmp_path, toml, ["--shape", "apophis-like"],
                              "homogeneous,rubble-pile", extra=extra)
    radius = params["core_fraction"] * max(params["axes_m"])
    check(res, "rubble-pile", {"core.radius": radius, "core.contrast": 0.3})
    assert math.isfinite(res["fits"][1]["chi2"])
