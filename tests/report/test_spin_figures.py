"""Spin-state figures (report/spin.py): drawn from a SpinSeries, written as PNG and PDF."""

import sys
from pathlib import Path

import numpy as np
import pytest

sys.path.insert(0, str(Path(__file__).parents[1] / "dynamics"))  # the spin tests' body
from test_spin import six_point_body

from flybyinv.dynamics import DOP853, InitialState, MassMomentGravity, propagate
from flybyinv.dynamics.spin import PUBLISHED_SPINS
from flybyinv.dynamics.spin_series import spin_change
from flybyinv.report.figures import save_figure
from flybyinv.report.spin import pole_track_figure, spin_evolution_figure

R0 = np.array([-165344.684, -60869.150, -78313.512]) * 1e3   # issue 8, 2029-04-13 13:30 TDB
V0 = np.array([4.428878, 2.949831, 3.153686]) * 1e3


@pytest.fixture(scope="module")
def apophis_series():
    body = six_point_body((0.61, 0.965, 1.0))
    st = PUBLISHED_SPINS["pravec2014"].state(inertia=body.inertia_tensor)
    tr = propagate(body, InitialState(R0, V0, st.q, st.omega), 600.0 * 240,
                   gravity=MassMomentGravity(2), integrator=DOP853(rtol=1e-11),
                   output_step=600.0)
    return tr, tr.spin_history(body)


def test_figures_are_written(apophis_series, tmp_path):
    tr, series = apophis_series
    tp = float(tr.t[np.argmin(tr.distance)])
    fig = spin_evolution_figure(series, perigee_time=tp, title="test")
    assert len(fig.axes) >= 4
    paths = save_figure(fig, tmp_path / "spin")
    paths += save_figure(pole_track_figure(series), tmp_path / "pole")
    assert all(p.exists() and p.stat().st_size > 1000 for p in paths)
    assert {p.suffix for p in paths} == {".png", ".pdf"}


def test_2029_encounter_changes_the_spin_state(apophis_series):
    # Degree-2 tide of a point-mass Earth on the Pravec 2014 state (phases 0, 0), from 8.28 h
    # before perigee: measured P_phi x1.11, P_psi x1.45, pole shift 20 deg; the literature
    # expects rate changes of x0.5-x2 and pole shifts >~ 10 deg. Asserted loosely (the numbers
    # depend on the unknown phases): a change of > 1 % in each period and > 5 deg in the pole.
    tr, series = apophis_series
    change = spin_change(series, (0.0, 1800.0), (30 * 3600.0, float(tr.t[-1])))
    assert abs(change["p_phi_ratio"] - 1) > 0.01
    assert abs(change["p_psi_ratio"] - 1) > 0.01
    assert change["pole_shift_deg"] > 5.0
    assert change["before"]["mode"] == change["after"]["mode"] == "SAM"
