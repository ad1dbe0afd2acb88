"""Estimator options as objects (issue 19, item 4): one frozen dataclass per estimator holds its
options, defaults, checks and documentation; the front end, the CLI and the campaign file parse
into it, and the estimate records it."""

import dataclasses
import json
import re

import numpy as np
import pytest

import flybyinv.invert as inv
from flybyinv.errors import EstimationError
from flybyinv.invert.registry import COM_METHODS, INERTIA_METHODS, MEASURED_METHODS

CLASSES = sorted({spec.options for reg in (INERTIA_METHODS, COM_METHODS, MEASURED_METHODS)
                  for spec in reg.values()}, key=lambda c: c.__name__)
BOX = np.array([[-120.0, 120.0], [-250.0, 250.0], [-170.0, 170.0]])


@pytest.mark.parametrize("cls", CLASSES, ids=lambda c: c.__name__)
def test_each_options_class_documents_and_checks_its_defaults(cls):
    default = cls()   # the defaults pass their own checks
    assert dataclasses.is_dataclass(cls) and cls.__dataclass_params__.frozen
    with pytest.raises(dataclasses.FrozenInstanceError):
        default.__setattr__(cls.names()[0], None)
    for name in cls.names():   # the generated numpydoc section names each option and default
        default_text = repr(getattr(default, name)).replace("*", r"\*")
        assert f"{name} : " in cls.__doc__ and f"default {default_text}" in cls.__doc__, name
    # reStructuredText: a bare "|" starts a substitution (Sphinx -W fails on it); "*" escaped
    assert "|" not in re.sub(r"``[^`]*``", "", cls.__doc__), cls.__name__
    assert cls.from_mapping(default.to_dict()) == default   # a record reads back
    json.dumps(default.to_dict())


def test_registry_keys_match_their_classes():
    for reg in (INERTIA_METHODS, COM_METHODS, MEASURED_METHODS):
        for name, spec in reg.items():
            assert spec.options.method == name, (name, spec.options)


def test_a_bad_option_is_named_with_its_rule_and_an_unknown_one_gets_a_suggestion():
    with pytest.raises(EstimationError, match=r"`max_nfev` must be an integer >= 1, got 0"):
        inv.BatchOptions(max_nfev=0)
    with pytest.raises(EstimationError, match=r"`starts` must be one of 'auto', 'staged', "):
        inv.BatchOptions(starts="many")
    with pytest.raises(EstimationError, match=r"unknown option `max_nfv` .*did you mean "
                                              r"`max_nfev`"):
        inv.BatchOptions.from_mapping({"max_nfv": 3}, source="estimator[0].options")
    with pytest.raises(EstimationError, match="`savgol_order` applies only with"):
        inv.PaperPsoInertiaOptions(savgol_order=2)   # a rule between two options
    with pytest.raises(EstimationError, match="requires `truth=`"):
        inv.PaperPsoInertiaOptions(start="truth-centred").check_truth(None)


def test_replace_checks_the_new_values_and_changed_lists_what_differs():
    o = inv.LinearOptions().replace(reweight=1, com_offset=(1.0, 2.0, 3.0))
    assert o.changed() == {"reweight": 1, "com_offset": [1.0, 2.0, 3.0]}
    assert "reweight=1" in repr(o)
    with pytest.raises(EstimationError, match="`reweight` must be an integer >= 0"):
        o.replace(reweight=-1)
    with pytest.raises(EstimationError, match="unknown option `bogus`"):
        o.replace(bogus=1)


def test_linear_bound_rule_lives_in_its_options():
    o = inv.LinearOptions().for_body(BOX, digits=3)
    assert o.octupole_bound is not None and o.octupole_bound > 0
    assert inv.LinearOptions(octupole_bound=5.0).for_body(BOX).octupole_bound == 5.0
    assert inv.LinearOptions(moments3=True).for_body(BOX).octupole_bound is None


def test_front_end_takes_the_object_a_dict_or_keywords_and_the_estimate_records_it(
        scipy_perigee):
    win = (0.0, 2000.0)
    by_kw = inv.invert_inertia(scipy_perigee, method="linear", window=win, reweight=1)
    by_obj = inv.invert_inertia(scipy_perigee, method="linear", window=win,
                                options=inv.LinearOptions(reweight=1))
    by_dict = inv.invert_inertia(scipy_perigee, method="linear", window=win,
                                 options={"reweight": 1})
    assert by_kw.options == by_obj.options == by_dict.options
    assert by_kw.options.reweight == 1 and isinstance(by_kw.options, inv.LinearOptions)
    np.testing.assert_array_equal(by_kw.x, by_obj.x)   # same options, same numbers
    d = by_kw.to_dict()
    assert d["options"]["reweight"] == 1 and d["options_class"] == "LinearOptions"
    json.dumps(d)
    with pytest.raises(EstimationError, match=r"\['reweight'\] given both"):
        inv.invert_inertia(scipy_perigee, method="linear", options={"reweight": 1}, reweight=2)
    with pytest.raises(EstimationError, match="`options` must be a LinearOptions or a dict"):
        inv.invert_inertia(scipy_perigee, method="linear", options=inv.BatchOptions())


def test_typed_fields_replace_the_free_meta(scipy_perigee):
    est = inv.invert_inertia(scipy_perigee, method="linear", window=(0.0, 2000.0))
    assert est.torque_degree == 2 and est.force_model == "kepler"
    assert isinstance(est.flags, tuple)
    for key in ("flags", "torque_degree", "force_model"):
        assert key not in est.meta, key
    np.testing.assert_allclose(est.sigma, np.sqrt(np.diag(est.covariance)), rtol=0, atol=0)
    d = est.to_dict()
    assert d["torque_degree"] == 2 and d["force_model"] == "kepler" and d["flags"] == list(
        est.flags)
