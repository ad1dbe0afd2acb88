"""Issue 16: the force model and the noise are read by one rule in every stage, so a campaign
draw, the API and the CLI give the same estimate on the same perturbed observations."""

import json

import numpy as np
import pytest

from flybyinv.campaign.draw import draw_seeds, execute_draw
from flybyinv.campaign.spec import parse_campaign
from flybyinv.campaign.truth import simulate_truth, truth_trajectory
from flybyinv.cli import main
from flybyinv.invert import invert_com_offset
from flybyinv.observe import observe, write_observations
from flybyinv.observe.noise_spec import noise_from_spec

CAMPAIGN = {
    "campaign": {"name": "j2-joint", "scenarios": ["paper-ellipsoid-uniform"], "seed": 11,
                 "draws": 1},
    # Earth J2 on: a force model beyond Kepler that the truth flies and the draws must fly too
    "scenario": {"overrides": {"body": {"n_points": 1000},
                               "propagation": {"duration": 20000.0, "dt": 10.0,
                                               "output_step": 10.0,
                                               "perturbations": ["earth_j2"]}}},
    "observation": {"cadence": 20.0, "window": [0.0, 20000.0]},
    "estimator": [{"name": "joint", "family": "com_offset", "method": "joint"}],
    "configuration": [{"name": "baseline"}],
}


@pytest.fixture(scope="module")
def draw():
    campaign = parse_campaign(CAMPAIGN, source="test")
    truth, sim, windows = simulate_truth(campaign, 0)
    conf = campaign.configurations[0]
    payload = {"scenario": 0, "configuration": 0, "draw": 0, "entropy": campaign.seed,
               "noise": dict(conf.noise), "kind": conf.kind, "cadence": conf.cadence,
               "window": list(windows[0]), "truth_file": None,
               "estimators": [(e.name, e.family, e.method, e.options)
                              for e in campaign.estimators_for(conf.name)]}
    return campaign, truth, sim, payload, execute_draw(payload, truth)


def test_the_truth_carries_its_force_model(draw):
    _, truth, sim, _, _ = draw
    traj = truth_trajectory(truth)
    model = observe(traj, truth["com_offset"]).model
    assert model.force_model == "earth_j2"
    assert model.same_force_model(sim.observations.model.perturbations)


def test_campaign_api_and_cli_agree(draw, tmp_path, capsys):
    campaign, truth, _, payload, result = draw
    stored = result["estimates"][0]   # (far from perigee: status -2, the numbers still compare)
    assert stored["x"][0] is not None, stored["message"]
    # the same observations, rebuilt from the draw's seed as execute_draw builds them
    seeds = draw_seeds(campaign.seed, (0, 0, 0), 1)
    noise = noise_from_spec({**payload["noise"], "kind": payload["kind"]})
    obs = observe(truth_trajectory(truth), truth["com_offset"], cadence=payload["cadence"],
                  window=tuple(payload["window"]), noise=noise,
                  rng=np.random.default_rng(seeds[0]))
    api = invert_com_offset(obs, method="joint", bounds=truth["bounds"],
                            rng=np.random.default_rng(seeds[1]))
    assert api.force_model == "earth_j2" and api.meta["force_model_source"] == "data"
    # the joint fit is deterministic (no random start): bit-for-bit the same numbers
    np.testing.assert_array_equal(api.x, stored["x"])
    assert api.status == stored["status"]
    path = tmp_path / "obs.ecsv"
    write_observations(obs, path)
    main(["invert", str(path), "--body", "ellipsoid:200,250,170", "--method", "batch",
          "--com-method", "joint", "--json"])
    cli = json.loads(capsys.readouterr().out)["com_offset"]
    # written with repr, read back bit for bit: the CLI's fit is the same fit
    np.testing.assert_allclose(cli["x"], stored["x"], rtol=0, atol=1e-12)
    assert cli["force_model"] == "earth_j2"
