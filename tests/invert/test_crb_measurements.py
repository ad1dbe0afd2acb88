"""The Cramér–Rao bound takes the instrument measurements (issue 17, item 4): chained through
the same sensitivities as r_o and v_o, its offset bound equals the joint fit's formal sigma
when the attitude is pinned (the fit treats it as known)."""

import warnings

import measured_truth as T
import numpy as np

from flybyinv.body import Ellipsoid, build_body
from flybyinv.invert.crb import cramer_rao_bound
from flybyinv.invert.offset.joint_measured import JointMeasuredOptions, joint_measured
from flybyinv.observe import NoiseModel, observe


def test_bound_from_measurements_equals_the_fit_sigma():
    # A uniform sphere (every axis principal, no torque: the bound's own attitude arc is the
    # Kepler truth's fixed-axis spin) over the first 50 000 s (Goldstone's first passes);
    # the bound of the orbit and offset from the translational data alone with the attitude
    # known (``com_sigma_translation_data_only``, the fit's own assumption) equals the fit's
    # formal sigma on the same measurements to 2 % (the bound's attitude comes from its own
    # arc, the fit's from the truth's samples); the full bound, which also uses the attitude
    # data's information on the orbit through the torque, is tighter.
    body = build_body(Ellipsoid(170.0, 170.0, 170.0), n_points=1500)
    truth = T.trajectory(50000.0, 60.0)
    data = T.radar_and_astrometry(truth, draw_noise=False, cadence=1200.0)
    t0 = min(float(d.t.min()) for d in data)
    att = observe(truth, T.C, cadence=1200.0, window=(t0 - 1.0, truth.t[-1]),
                  noise=NoiseModel(attitude=1e-9, angular_velocity=1e-12, kind="absolute"),
                  rng=0, observables=("attitude", "angular_velocity"))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        crb = cramer_rao_bound((body, truth), observations=att, measurements=data,
                               moments3=False, max_step=60.0)
        x0, _ = T.apriori(data)
        est = joint_measured(data, attitude=truth, bounds=np.array([[-250.0, 250.0]] * 3), x0=x0,
                             options=JointMeasuredOptions(perturbations=None))
    fit_sigma = np.sqrt(np.diag(est.covariance))
    assert crb.meta["measurements"] == {d.kind: len(d) for d in data}
    tr_only = np.array(crb.meta["com_sigma_translation_data_only"])
    assert np.allclose(tr_only, fit_sigma, rtol=0.02), (tr_only, fit_sigma)
    assert np.all(crb.com_sigma <= tr_only * 1.0001)
