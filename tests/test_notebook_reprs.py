"""Notebook manners: the values a user holds print as one short line with shapes and units (no
array dump), and estimates render as an HTML table."""

from __future__ import annotations

import numpy as np
import pytest

from flybyinv.campaign import load_campaign, open_store
from flybyinv.dynamics import Trajectory
from flybyinv.invert import ComOffsetEstimate, InertiaEstimate, InversionResult
from flybyinv.observe import Observations

N = 5000          # big enough that any array dump would show


def _short(text: str, limit: int = 300) -> None:
    assert len(text) < limit, f"{len(text)} characters: {text}"
    assert "array(" not in text and "[[" not in text and "..." not in text.replace("..", "", 1)


def _unit_quaternions(n):
    q = np.random.default_rng(0).normal(size=(n, 4))
    return q / np.linalg.norm(q, axis=1, keepdims=True)


def test_trajectory_repr_names_shapes_and_units():
    t = np.arange(N) * 5.0
    tr = Trajectory(t, np.full((N, 3), 4e7), np.full((N, 3), 3e3), _unit_quaternions(N),
                    np.full((N, 3), 1e-4), meta={"gravity": "mass-moments", "integrator": "RK4"})
    text = repr(tr)
    _short(text)
    for part in (f"{N} samples", f"r_c ({N}, 3) m", f"v_c ({N}, 3) m/s", f"q ({N}, 4)",
                 f"omega ({N}, 3) rad/s", "RK4"):
        assert part in text, (part, text)


def test_observations_repr_names_shapes_units_and_absent_observables():
    t = np.arange(N) * 5.0
    obs = Observations(t, r_o=np.full((N, 3), 4e7), v_o=np.full((N, 3), 3e3), q=None,
                       omega=None, sigma_r=np.full((N, 3), 4.0), sigma_v=np.full((N, 3), 3e-4),
                       meta={"observables": ["position", "velocity"], "track": "radar"})
    text = repr(obs)
    _short(text)
    assert f"r_o ({N}, 3) m" in text and f"v_o ({N}, 3) m/s" in text
    assert "omega" not in text.split(";")[1]          # absent observables are not listed
    assert "track radar" in text


def _common(dim, **kw):
    return {"fitness": 0.0, "nit": 1, "nfev": 1, "wall_time": 0.1, "method": "batch",
            "seed": 0, "status": 1, "message": "converged", "history_x": np.zeros((2000, dim)),
            "history_f": np.zeros(2000), **kw}


@pytest.fixture
def estimates():
    inertia = InertiaEstimate(**_common(5), x=np.array([1.29812, 1.36321, 1e-3, -2e-3, 4e-4]),
                              covariance=np.diag([9e-16, 1.6e-15, 4e-16, 1e-16, 2.5e-17]),
                              truth=np.array([1.29812, 1.36321, 1e-3, -2e-3, 4e-4]),
                              errors=np.zeros(5))
    com = ComOffsetEstimate(**_common(3, method="paper-pso", status=-4, covariance=None,
                                      covariance_reason="the PSO gives none"),
                            x=np.array([-12.3, 1.0, 0.5]))
    return inertia, com


def test_estimate_repr_is_short_with_values_sigma_and_status(estimates):
    inertia, com = estimates
    text = repr(inertia)
    _short(text)
    assert "batch" in text and "x (5,)" in text and "Iyy/Ixx=1.29812±3e-08" in text
    assert "status 1>" in text
    text = repr(com)
    _short(text)
    assert "x (3,) m in B" in text and "rho_x=-12.3" in text
    assert "no covariance" in text and "(not trusted)" in text
    both = repr(InversionResult(inertia, com))
    _short(both, 600)
    assert both.count("\n") == 2


def test_estimate_html_is_a_table_with_sigma_truth_and_error(estimates):
    inertia, com = estimates
    html = inertia._repr_html_()
    assert html.startswith("<table>") and html.count("<tr>") == 1 + 5
    assert "<th>σ</th>" in html and "<th>truth</th>" in html and "3e-08" in html
    html = com._repr_html_()
    assert html.count("<tr>") == 1 + 3 and "<th>truth</th>" not in html
    assert "no covariance: the PSO gives none" in html


def test_campaign_store_repr_counts_draws_without_dumping_rows(tmp_path):
    from pathlib import Path

    tiny = Path(__file__).parent / "campaign" / "tiny.toml"
    store = open_store(tmp_path / "s.sqlite", load_campaign(tiny))
    text = repr(store)
    _short(text)
    assert "s.sqlite" in text and "0 finished draws" in text
    store.close()
    assert "not readable" in repr(store)


def test_reproduction_settings_table_reads_every_setting():
    from dataclasses import fields

    from flybyinv.report.reproduction import settings_markdown
    from flybyinv.studies import ReproduceSettings

    settings = ReproduceSettings.quick(shape_file="apophis.obj", shape_units="km")
    lines = settings_markdown(settings)
    assert lines[:2] == ["| setting | value |", "|---|---|"]
    assert len(lines) == 3 + len(fields(settings))          # version + one row per setting
    assert "| shape model of the Apophis cases (`shape_file`) | `apophis.obj` |" in lines
    assert "| PSO iterations (`max_iter`) | 1,000 |" in lines
