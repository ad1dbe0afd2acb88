"""The centre-of-mass jump ``dc`` as a parameter of the joint orbit fit (issue 20).

Data: ``_change_data`` (tumbling tilted ellipsoid, 8 h through perigee, positions, velocities,
attitude and angular velocity every 120 s; the package's coupled degree-4 flight through the
jump, ``propagate_with_change``)."""

import sys
from pathlib import Path

import numpy as np
import pytest
from scipy import stats

sys.path.insert(0, str(Path(__file__).parents[1] / "inertia"))
import _change_data as D
import _synthetic as S

from flybyinv.invert.offset.change import fit_offset_change
from flybyinv.observe import NoiseModel
from flybyinv.studies.change import offset_change_bound

T_C = D.T_PERIGEE + 3600.0
DC = np.array([5.0, -3.0, 2.0])


def test_noise_free_jump_is_recovered():
    jump = fit_offset_change(D.observations((T_C, (0.0,) * 6, tuple(DC))), gm=S.GM, t_c=T_C)
    none = fit_offset_change(D.observations(None), gm=S.GM, t_c=T_C)
    # the Kepler model of the coupled degree-4 orbit leaves a floor in c and dc (observed
    # 1e-4 m and 4e-5 m, the same with and without the jump); the fit is linear in dc, so
    # the jump itself is recovered to the done-when 1e-6 of its size above the floor
    # (observed 5e-9)
    assert np.abs(none.dc).max() < 1e-3
    assert np.abs(jump.dc - none.dc - DC).max() <= 1e-6 * np.abs(DC).max()
    assert jump.p_value < 1e-12 and jump.lr > 1e6


@pytest.fixture(scope="module")
def null_fits():
    noise = NoiseModel.paper_baseline()
    return [fit_offset_change(D.observations(None, noise=noise, seed=4000 + k), gm=S.GM,
                              t_c=T_C) for k in range(50)]


def test_no_jump_lr_is_chi_square_3_and_sigma_is_the_scatter(null_fits):
    lr = np.array([f.lr for f in null_fits])
    # chi2(3) over 50 draws: mean 3 +- sqrt(6/50) = 0.35 (3 sigma), KS against chi2(3)
    assert abs(lr.mean() - 3.0) < 3 * 0.35, lr.mean()
    assert stats.kstest(lr, stats.chi2(3).cdf).pvalue > 1e-3
    d = np.array([f.dc for f in null_fits])
    # each sigma's sampling error over 50 draws is 10 %; 3.5 sigma
    ratio = d.std(axis=0, ddof=1) / null_fits[0].sigma_dc
    assert np.all(np.abs(ratio - 1.0) < 0.35), ratio


def test_sigma_equals_the_maps_bound(null_fits):
    obs = D.observations(None, noise=NoiseModel.paper_baseline(), seed=4000)
    traj = D.trajectory(None)[0]
    C = offset_change_bound(obs, traj, T_C, S.GM)
    # the same model and weights, the bound at the truth's attitude and the fit at the
    # observed one (1e-4 rad: ~1e-4 relative); 1e-2 leaves room for the STM's differences
    np.testing.assert_allclose(null_fits[0].sigma_dc, np.sqrt(np.diag(C)), rtol=1e-2)
