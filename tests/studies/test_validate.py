"""The README's validation table is what `flybyinv validate` measures, and each row meets its bound.

Two assertions per figure: (1) the README quotes the measured value within a factor 10
(|log10(readme / measured)| < 1: the figures are rounded to two digits and vary with the machine's
floating-point rounding and, for the inversion, the PSO stream by well under 10x; a figure mutated
by 10x fails); (2) the measured value is below the physics bound that
:mod:`flybyinv.studies.validate` states with its reason (a degree-3 gravity model, a broken
invariant or a slipped Kepler solver would fail it).
"""

import math
import re
from pathlib import Path

import pytest

from flybyinv.cli import main
from flybyinv.studies.validate import validate, validation_markdown

README = Path(__file__).resolve().parents[2] / "README.md"
NUMBER = re.compile(r"(?<![\w.])(\d+(?:\.\d+)?e[-+]?\d+|0)(?![\w.])")


@pytest.fixture(scope="module")
def rows():
    return validate(large=True)


def readme_table() -> dict:
    """``{check text: [numbers of the result cell]}`` from the README's validate block."""
    text = README.read_text()
    block = text.split("<!-- validate:begin -->")[1].split("<!-- validate:end -->")[0]
    out = {}
    for line in block.strip().splitlines()[2:]:
        cells = [c.strip() for c in re.split(r"(?<!\\)\|", line.strip()[1:-1])]  # not "\\|"
        out[cells[0]] = [float(x) for x in NUMBER.findall(cells[1].replace("\\|", ""))]
    return out


def agrees(readme: float, measured: float) -> bool:
    if readme == 0 or measured == 0:
        return readme == measured
    return abs(math.log10(readme / measured)) < 1.0


def test_every_row_meets_its_physics_bound(rows):
    for r in rows:
        assert r.passed, (r.key, r.values, r.bounds)
        assert set(r.bounds) == set(r.values)


def test_readme_table_quotes_the_measured_values(rows):
    table = readme_table()
    assert len(table) == len(rows), "README validation table and `validate` rows differ"
    for r in rows:
        assert r.check in table, f"README has no row {r.check!r}"
        quoted = table[r.check]
        measured = list(r.values.values())
        assert len(quoted) == len(measured), (r.check, quoted, measured)
        for q, m in zip(quoted, measured):
            assert agrees(q, m), f"{r.check}: README {q:g}, measured {m:g}"


def test_a_figure_off_by_ten_fails_the_comparison(rows):
    # the comparison itself has teeth: every measured figure, scaled by 10 either way, fails
    for r in rows:
        for m in r.values.values():
            if m != 0:
                assert not agrees(10.0 * m, m) and not agrees(m / 10.0, m)
                assert agrees(float(f"{m:.1e}"), m)


def test_printed_table_is_the_readme_format(rows):
    text = validation_markdown(rows)
    assert text.splitlines()[0].startswith("| check | result |")
    assert all(r.check in text and r.result in text for r in rows)


def test_cli_exit_code_and_unknown_row(capsys):
    assert main(["validate", "kepler"]) == 0
    out = capsys.readouterr().out
    assert "point mass vs analytic Kepler" in out and " m |" in out
    assert main(["validate", "no-such-row"]) == 2
    assert "no-such-row" in capsys.readouterr().err
