"""Every script in examples/ runs as shipped (the README's "Your own flyby" tutorial)."""

from __future__ import annotations

import runpy
import sys
from pathlib import Path

import pytest

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"
SCRIPTS = sorted(p.name for p in EXAMPLES.glob("*.py"))


def test_there_are_examples():
    assert {"custom_body_from_inertia.py", "orbit_from_elements.py",
            "invert_my_ecsv.py"} <= set(SCRIPTS)


@pytest.mark.parametrize("script", SCRIPTS)
def test_example_runs(script, monkeypatch, capsys):
    monkeypatch.setattr(sys, "argv", [script])
    runpy.run_path(str(EXAMPLES / script), run_name="__main__")
    out = capsys.readouterr().out
    assert out.strip()                      # it reports something
    if script == "custom_body_from_inertia.py":
        assert "A/C = 0.610000, B/C = 0.965000" in out and "refused:" in out
    if script == "orbit_from_elements.py":
        assert "|r| = 38011.5 km" in out    # the closest sample is the perigee (q)
    if script == "invert_my_ecsv.py":
        assert "status: 1" in out
    if script == "interior_hypotheses.py":   # the bilobed truth: homogeneous out, bilobed in
        assert "preferred (consistent, lowest BIC, optimum inside the box): bilobed" in out
        rows = {line.split()[0]: line.split()[-1] for line in out.splitlines() if line.strip()}
        assert rows["homogeneous"] == "excluded" and rows["bilobed"] == "consistent"
    if script == "apophis_2029_tracking.py":  # the full model's perigee, passes, a trusted fit
        assert "closest approach 38011.4" in out and "passes 31620-47160 s" in out
        assert "status: 1" in out


def test_invert_example_reads_a_given_file(tmp_path, monkeypatch, capsys):
    from flybyinv.scenarios import load_scenario, simulate
    sim = simulate(load_scenario(EXAMPLES / "own_flyby.toml").replace(
        propagation={"duration": 6000.0, "output_step": 5.0}, observation={"cadence": 5.0}),
        tmp_path)
    assert sim.body.moments_source == "inertia"
    monkeypatch.setattr(sys, "argv", ["invert_my_ecsv.py", str(tmp_path / "observations.ecsv")])
    runpy.run_path(str(EXAMPLES / "invert_my_ecsv.py"), run_name="__main__")
    out = capsys.readouterr().out
    assert "wrote" not in out and "ratios" in out
