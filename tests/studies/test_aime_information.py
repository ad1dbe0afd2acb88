"""The information flybyinv adds on AIME's geometry (issue 18 item 4): one sigma table, one case.

Every column is built on the same flight (``aime-reference-asymmetric``: the same trajectory, the
same 825 samples, the same body) and, but for ``spin_only_fit``, in the same parameter space (the
Cramer-Rao bound's). Adding data to the same unknowns cannot widen a sigma, so the joint columns
must be <= their spin-only / state-only partners (to rounding, 1e-9 relative); the spin-only
Fisher matrix built in the bound's space must give fit_spin's formal sigma (its own
parameterisation, z-y-z gamma0 and K's, and its own 60 s propagation vs 20 s here): agreement to 1e-3 allows the
step difference (measured 8e-9).
"""

import json

import pytest

from flybyinv.studies.aime import aime_case
from flybyinv.studies.aime_information import K_NAMES, format_information, information_table


@pytest.fixture(scope="module")
def table():
    return information_table(case_run=aime_case("asymmetric"))


def test_joint_sigma_is_at_most_the_spin_only_sigma(table):
    s = table["sigma"]
    assert table["names"] == list(K_NAMES) and len(K_NAMES) == 9
    for k in K_NAMES:
        assert s["joint_aime"][k] <= s["spin_only_aime"][k] * (1 + 1e-9), k
        assert s["joint_all_free"][k] <= s["state_all_free"][k] * (1 + 1e-9), k
        # the state data add real information: every sigma shrinks by > 2x (measured 4-22x)
        assert table["ratio_joint_to_spin"][k] < 0.5, k


def test_the_numbers_come_from_the_same_case(table):
    s = table["sigma"]
    for k in K_NAMES:
        assert s["spin_only_aime"][k] == pytest.approx(s["spin_only_fit"][k], rel=1e-3), k
    assert table["scenario"] == "aime-reference-asymmetric"
    assert table["truth_K22_K20"] == pytest.approx(table["truth_K22_K20_spin_fit"], abs=1e-12)
    assert table["truth_K22_K20"] == pytest.approx([0.052, -0.202], abs=1e-12)
    assert table["n_samples"] == 825 and table["window_s"] == [0.0, 98880.0]


def test_table_is_printed_and_json_able(table):
    text = format_information(table)
    assert all(f"| {k} |" in text for k in K_NAMES)
    assert json.loads(json.dumps(table))["sigma"]["joint_aime"]["K20"] > 0
