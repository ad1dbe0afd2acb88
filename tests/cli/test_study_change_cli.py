"""``flybyinv study change --quick`` end to end (issue 20): exit code, the files it writes and
values that say the map and the Monte Carlo are sane (~50 s on 2 shared cores: slow list)."""

import json
import math

import pytest

from flybyinv.cli import main


@pytest.fixture(scope="module")
def quick_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("change")
    rc = main(["study", "change", "--quick", "--out", str(out), "--quiet"])
    return rc, out


def test_study_change_quick_writes_numbers_and_figures(quick_run):
    rc, out = quick_run
    assert rc == 0
    for name in ("change.json", "change.md", "change_map.png", "change_map.pdf",
                 "change_map_ramses.png", "change_map_ramses.pdf"):
        assert (out / name).stat().st_size > 1000, name
    assert (out / "change_map.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert (out / "change_map.pdf").read_bytes()[:5] == b"%PDF-"
    r = json.loads((out / "change.json").read_text())
    rows = [x for x in r["map"]["rows"] if x["noise_factor"] == 1.0]
    # --quick maps perigee + 1, 4, 24 h; each row finite and positive
    assert [x["t_c_after_perigee_h"] for x in rows] == [1.0, 4.0, 24.0]
    for x in rows:
        # docs/change.md's full run: 5.5e3, 2.9e3, 2.5e3 kg (directed); the bound is
        # deterministic, so a factor 2 either side only fails when the bound itself changed
        assert 1.2e3 < x["slide_mass_5sigma_kg"] < 1.1e4, x
        # omnibus (6 unknown directions, p 5.7e-7, 90 % power) needs more than directed 5 sigma
        assert x["slide_mass_omnibus_kg"] > x["slide_mass_5sigma_kg"]
        assert math.isfinite(x["slide_mass_from_dc_5sigma_kg"])
    # noise x10 is mass x10: the bound is linear in the noise (to rounding)
    k10 = {x["t_c_after_perigee_h"]: x for x in r["map"]["rows"] if x["noise_factor"] == 10.0}
    for x in rows:
        assert k10[x["t_c_after_perigee_h"]]["slide_mass_5sigma_kg"] == pytest.approx(
            10 * x["slide_mass_5sigma_kg"], rel=1e-6)
    mc = r["monte_carlo"]
    n, s = mc["null"], mc["slide"]
    assert (n["draws"], s["draws"]) == (20, 10)
    # 20 null draws: mean of chi2(6) is 6 +- sqrt(12/20) = 0.77; 4 sigma
    assert abs(n["lr_mean"] - 6.0) < 4 * 0.77
    # 10 draws of the directed z at the 5-sigma slide: N(5, 1), mean +- 0.32; 4 sigma
    assert abs(s["z_mean"] - 5.0) < 4 * 0.32
    # the Bayes factor per prior width: no change favours "no change" (B10 < 1) in the median
    # at every width (Occam: ln B10 ~ -6 ln(tau / sigma)); the 5-sigma slide favours "change"
    # at the default width
    bn, bs = n["bayes_factor"]["by_prior"], s["bayes_factor"]["by_prior"]
    assert all(v["median_ln_B10"] < 0 for v in bn.values())
    assert bs["1e-05"]["median_ln_B10"] > bn["1e-05"]["median_ln_B10"]
    # ground + Ramses (--quick: perigee -3, 0, +1, +4 h): before the first ground pass only
    # Ramses gives a "before"; after it Ramses adds < 1 % to the ground's bound
    ra = {(x["t_c_after_perigee_h"], x["plan"]): x for x in r["ramses"]["rows"]}
    assert not ra[(0.0, "ground")]["testable"] and ra[(0.0, "ground + Ramses")]["testable"]
    assert ra[(1.0, "ground + Ramses")]["slide_mass_5sigma_kg"] == pytest.approx(
        ra[(1.0, "ground")]["slide_mass_5sigma_kg"], rel=0.01)
    md = (out / "change.md").read_text()
    assert "Bayes factor B10" in md and "## Ground + Ramses" in md
    assert "Monte Carlo at t_c = perigee + 1 h" in md and "| 24 | 1 |" in md
