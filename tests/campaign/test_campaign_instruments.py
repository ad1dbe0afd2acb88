"""Campaigns with noise in instrument units (issue 17, item 6): a grid of radar/astrometry
precision levels on a scenario with ``[[tracking.measurement]]`` tracks, drawn through the
tracks' InstrumentNoise record and fitted by the measured joint fit."""

import json
import sqlite3

import numpy as np
import pytest
from _short_radar import END, short_radar_toml

from flybyinv.campaign.run import run_campaign
from flybyinv.campaign.spec import parse_campaign
from flybyinv.errors import CampaignError

BASE = {"radar_delay_us": 0.2, "radar_doppler_hz": 0.1, "astrometry_arcsec": 0.05,
        "astrometry_night_arcsec": 0.02}


def campaign(tmp, factors=(1.0, 10.0), draws=3):
    return parse_campaign({
        "campaign": {"name": "instruments", "seed": 7, "draws": draws,
                     "scenarios": [str(short_radar_toml(tmp))]},
        "observation": {"cadence": 600.0, "window": [0.0, END]},
        "estimator": [{"family": "com_offset", "method": "joint-measured"}],
        "configuration": [{"name": f"x{f:g}", "noise": "none",
                           "instruments": {k: v * f for k, v in BASE.items()}}
                          for f in factors],
        "crb": {"enabled": False}}, source="test")


def test_two_instrument_levels_are_stored_and_sigma_scales_with_them(tmp_path):
    # Every instrument's sigma x10 (same times, same geometry): the joint fit's sigma is x10
    # to <= 1 % (the Jacobian is evaluated at each draw's estimate, which moves by ~sigma: a
    # nonlinearity far below 1 %); the errors are noise at their sigma (|error| <= 5 sigma).
    c = campaign(tmp_path)
    assert [x.instruments["radar_delay_us"] for x in c.configurations] == [0.2, 2.0]
    store = tmp_path / "s.sqlite"
    run_campaign(c, store, workers=1, progress=False)
    con = sqlite3.connect(str(store))
    rows = con.execute("SELECT configuration_index, draw, parameter_index, sigma, error FROM "
                       "estimates").fetchall()
    meta = dict(con.execute("SELECT * FROM meta").fetchall())
    con.close()
    stored = json.loads(meta["campaign_json"])["configurations"]     # the levels, as defined
    assert [x["instruments"]["radar_delay_us"] for x in stored] == [0.2, 2.0]
    sig = {}
    for conf, draw, comp, s, e in rows:
        assert s is not None and abs(e) <= 5 * s
        sig.setdefault(conf, {})[(draw, comp)] = s
    assert set(sig) == {0, 1} and len(sig[0]) == len(sig[1]) == 3 * 3
    ratio = np.array([sig[1][k] / sig[0][k] for k in sig[0]])
    assert np.all(np.abs(ratio / 10.0 - 1.0) <= 0.01), ratio


def test_bad_instrument_axis_names_the_field(tmp_path):
    with pytest.raises(CampaignError, match=r"configuration\[0\].instruments.*unknown "
                                            r"instrument axis 'radar_delay_ns'"):
        parse_campaign({
            "campaign": {"name": "x", "draws": 1, "scenarios": [str(short_radar_toml(tmp_path))]},
            "estimator": [{"family": "com_offset", "method": "joint-measured"}],
            "configuration": [{"name": "a", "instruments": {"radar_delay_ns": 200.0}}]},
            source="test")
