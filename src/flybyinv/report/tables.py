"""Tables in the paper's layout (Table 3): true value, inverted value and error for each case.

Tables are generated from estimate values only. :func:`table3_rows` gives the numbers,
:func:`table3_markdown` formats them; the test suite parses the Markdown back and compares it with
the estimates."""

from __future__ import annotations

import numpy as np

from ..body.mass_model import ZERO_RATIO, ratio_errors

RATIO_NAMES = ("Iyy/Ixx", "Izz/Ixx", "Ixy/Ixx", "Ixz/Ixx", "Iyz/Ixx")
COM_NAMES = ("rho_x", "rho_y", "rho_z")


def fmt_value(x: float) -> str:
    return f"{x:.9g}"


def fmt_error(x: float) -> str:
    return f"{x:.2e}"


def table3_rows(cases: list[dict]) -> list[dict]:
    """One row per parameter: ``{"parameter", "kind", "cells": [(true, inverted, error), ...]}``.

    ``cases`` items hold ``label``, ``inertia`` and ``com_offset`` (estimates with ``x``,
    ``truth``, ``errors``). Ratio errors are relative (absolute for a zero true ratio, see
    :data:`ZERO_RATIO`), offset errors absolute (m), as in the paper.
    """
    rows = []
    for k, name in enumerate(RATIO_NAMES):
        rows.append({"parameter": name, "kind": "relative",
                     "cells": [_cell(c["inertia"], k) for c in cases]})
    for k, name in enumerate(COM_NAMES):
        rows.append({"parameter": name, "kind": "absolute (m)",
                     "cells": [_cell(c["com_offset"], k) for c in cases]})
    return rows


def _cell(est, k):
    truth = np.nan if est.truth is None else float(est.truth[k])
    err = np.nan if est.errors is None else float(est.errors[k])
    if est.truth is not None and len(est.x) == 5:  # ratios: absolute error for a zero truth
        err = float(ratio_errors(est.x, est.truth)[0][k])
    return truth, float(est.x[k]), err


def table3_markdown(cases: list[dict], caption: str) -> str:
    """Markdown table: a column pair (true, inverted (error)) per case."""
    rows = table3_rows(cases)
    head = "| Parameter | " + " | ".join(f"{c['label']}: true | {c['label']}: inverted (error)"
                                        for c in cases) + " |"
    sep = "|---|" + "---|---|" * len(cases)
    lines = [f"**{caption}**", "", head, sep]
    for i, row in enumerate(rows):
        if i == 0:
            lines.append("| **Moment of inertia ratios** (relative error) |" + " |" * (2 * len(cases)))
        if i == len(RATIO_NAMES):
            lines.append("| **Centre of mass (m)** (absolute error, m) |" + " |" * (2 * len(cases)))
        cells = " | ".join(
            f"{fmt_value(t)} | {fmt_value(x)} ({fmt_error(e)}"
            f"{' abs' if row['kind'] == 'relative' and abs(t) < ZERO_RATIO else ''})"
            for t, x, e in row["cells"])
        lines.append(f"| {row['parameter']} | {cells} |")
    return "\n".join(lines) + "\n"


def parse_table3_markdown(text: str) -> dict:
    """Inverse of :func:`table3_markdown` for tests: ``{parameter: [(true, x, err), ...]}``."""
    out = {}
    for line in text.splitlines():
        cols = [c.strip() for c in line.strip().strip("|").split("|")]
        if not cols or cols[0] not in RATIO_NAMES + COM_NAMES:
            continue
        cells = []
        for t, xe in zip(cols[1::2], cols[2::2]):
            x, e = xe.split(" (")
            cells.append((float(t), float(x), float(e.rstrip(")").removesuffix(" abs"))))
        out[cols[0]] = cells
    return out
