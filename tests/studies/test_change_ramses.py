"""The ground + Ramses detection map of a change in the mass distribution (issue 20):
the local elimination against the direct Fisher inverse, the ground plan against the study's
own bound, and what Ramses adds before perigee (~10 s: slow list)."""

import warnings

import numpy as np
import pytest

from flybyinv.invert.inertia.change_bound import ChangeBound, change_bound
from flybyinv.studies import change_ramses as CR
from flybyinv.studies.change import Case, slide_direction, slide_geometry


@pytest.fixture(scope="module")
def plan():
    case = Case()
    t, F, n, _ = CR.ramses_imaging(case)
    return case, t, F, n, CR.PlanInformation(case, t, F)


def test_images_constrain_the_attitude_as_their_geometry_says(plan):
    case, t, F, n, _ = plan
    assert t[0] < case.t_perigee < t[-1]          # Ramses sees the body before perigee
    ev = np.linalg.eigvalsh(F)
    assert np.all(ev[n >= 3] > 0)
    # 1 px = 93 urad at 9.4 km is 0.88 m across the body; ~46 landmarks at ~150 m from the
    # centre: sigma ~ 0.88 / (150 sqrt(46 / 2)) ~ 1.2e-3 rad (observed median 1.3e-3 worst
    # axis); an order of magnitude either side only fails on a wrong partial or weight
    s = np.median(1.0 / np.sqrt(ev[:, 0]))
    assert 2e-4 < s < 1e-2, s


def test_local_elimination_equals_the_fisher_inverse_where_that_is_well_conditioned(plan):
    case, _, _, _, info = plan
    for h in (1.0, 8.0):
        t_c = case.t_perigee + 3600.0 * h
        for p in CR.PLANS:
            loc = info.bound(t_c, p)
            Fa, Fw = info.full_information(t_c, p)
            full = np.sqrt(np.diag(ChangeBound(t_c, Fa, Fw, None, None).change_covariance()))
            # two algebraically equal forms, condition <= 3e8: observed <= 2e-6 relative
            np.testing.assert_allclose(loc.sigma, full, rtol=1e-4, err_msg=f"{h} h {p}")


def test_ground_plan_matches_the_studys_bound(plan):
    case, _, _, _, info = plan
    t_c = case.t_perigee + 3600.0
    b = change_bound(case.att, gm=case.gm, t_c=t_c, truth=case.x11, orbit=case.orbit,
                     perturbations=case.pert)
    # 5 s sample grid started at the first Ramses image vs the study's checked dense grid
    # started at the first ground sample: observed 9e-9 relative
    np.testing.assert_allclose(info.bound(t_c, "ground").sigma, b.sigma, rtol=1e-4)


def test_ramses_makes_a_change_at_perigee_testable(plan):
    case, _, _, _, info = plan
    start, d = slide_geometry(case.body, case.scenario.body["semi_axes"])
    t_c = case.t_perigee
    g = slide_direction(case.body, start, d, t_c)
    assert info.bound(t_c, "ground") is None      # no ground sample before perigee + 0.5 h
    both, alone = info.bound(t_c, "ground + Ramses"), info.bound(t_c, "Ramses")
    m_both, m_alone = 5 * both.directed_sigma(g), 5 * alone.directed_sigma(g)
    # more data cannot lose information (to rounding); the ground's after arc helps: observed
    # 2.6e7 against 1.4e8 kg
    assert m_both <= m_alone * (1 + 1e-9)
    assert m_both < 0.5 * m_alone
    # the direct Fisher inverse is singular to double precision here (condition ~1e15-1e17):
    # the bound says so (infinite) instead of a pseudo-inverse's spurious ~1e3 kg
    Fa, Fw = info.full_information(t_c, "ground + Ramses")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        assert ChangeBound(t_c, Fa, Fw, None, None).directed_sigma(g) == np.inf
