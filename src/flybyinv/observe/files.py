"""Observation and trajectory files: ECSV (astropy) and plain CSV, both schema-checked.

File format (schema version 1)
------------------------------
Columns, one row per sample, float64, SI units:

=============================  ========  =====================================================
column                         unit      meaning
=============================  ========  =====================================================
``t``                          s         time since the epoch, strictly increasing
``r_o_x, r_o_y, r_o_z``        m         reference-point position in N (observations)
``v_o_x, v_o_y, v_o_z``        m/s       reference-point velocity in N (observations)
``r_c_x, r_c_y, r_c_z``        m         centre-of-mass position in N (trajectories)
``v_c_x, v_c_y, v_c_z``        m/s       centre-of-mass velocity in N (trajectories)
``q_w, q_x, q_y, q_z``         (none)    attitude quaternion, scalar first, B -> N, unit norm
``omega_x, omega_y, omega_z``  rad/s     angular velocity of B relative to N, in B
``sigma_r_x .. _z``            m         1-sigma of r_o (observations)
``sigma_v_x .. _z``            m/s       1-sigma of v_o (observations)
``sigma_att_x .. _z``          rad       1-sigma of the body-frame attitude-error rotation vector
``sigma_omega_x .. _z``        rad/s     1-sigma of omega (observations)
=============================  ========  =====================================================

Metadata: ``flybyinv_schema`` (1), ``flybyinv_table`` ("observations" or "trajectory"), then
the value's own ``meta`` — for observations ``frame``, ``epoch``, ``gm``, ``reference_point``,
``noise`` (dict: name, kind, position, velocity, attitude, angular_velocity), ``seed``,
``scenario``, ``cadence``, ``window``, ``flybyinv_version``. Metadata is written YAML/JSON-safe:
numpy values become Python numbers and lists, tuples lists, other objects their ``str``.

* **ECSV** (``.ecsv``): astropy ``Table``; units in the column header, metadata in the YAML
  header. float64 is written with ``repr`` and reads back bit for bit. ``flybyinv_schema`` is
  required.
* **CSV** (``.csv``): optional leading comment lines ``# key: value`` with ``value`` in JSON (one
  line per top-level key; a value that is not JSON is kept as text), then a header row whose
  cells are ``name[unit]`` (``t[s]``, ``r_o_x[m]``, ``v_o_x[m/s]``; quaternion columns have no
  unit: ``q_w`` or ``q_w[]``), then comma-separated numbers written with Python ``repr`` (exact
  round trip). Without metadata the file is read as schema 1.

Reading accepts extra columns (ignored) and any unit astropy can convert to the expected one
(``km`` -> ``m``, ``deg/s`` -> ``rad/s``, ...; the conversion is recorded in
``meta["unit_conversions"]``); it rejects incompatible units (``s`` for a position) and
anything else listed in :func:`read_observations` with :class:`~flybyinv.errors.ObservationFileError`.
"""

from __future__ import annotations

import os

import numpy as np

from ..dynamics.trajectory import Trajectory
from ._tables import QUAT_COLUMNS, read_table, resolve_format, write_table, xyz
from .observations import QUAT_NORM_TOL, Observations

OBSERVATION_COLUMNS = ([("t", "s")] + xyz("r_o", "m") + xyz("v_o", "m/s") + QUAT_COLUMNS
                       + xyz("omega", "rad/s") + xyz("sigma_r", "m") + xyz("sigma_v", "m/s")
                       + xyz("sigma_att", "rad") + xyz("sigma_omega", "rad/s"))
"""``(name, SI unit)`` of every column of an observations file, in file order."""

TRAJECTORY_COLUMNS = ([("t", "s")] + xyz("r_c", "m") + xyz("v_c", "m/s") + QUAT_COLUMNS
                      + xyz("omega", "rad/s"))
"""``(name, SI unit)`` of every column of a trajectory file, in file order."""

_OBS_VECTORS = ("r_o", "v_o", "omega", "sigma_r", "sigma_v", "sigma_att", "sigma_omega")
_TRAJ_VECTORS = ("r_c", "v_c", "omega")


def _split(value, vectors) -> dict:
    cols = {"t": value.t}
    for name in vectors:
        arr = getattr(value, name)
        cols.update({f"{name}_{a}": arr[:, j] for j, a in enumerate("xyz")})
    cols.update({n: value.q[:, j] for j, (n, _) in enumerate(QUAT_COLUMNS)})
    return cols


def _join(columns: dict, vectors) -> dict:
    out = {"t": columns["t"]}
    for name in vectors:
        out[name] = np.column_stack([columns[f"{name}_{a}"] for a in "xyz"])
    out["q"] = np.column_stack([columns[n] for n, _ in QUAT_COLUMNS])
    return out


def _check_path(path):
    if not isinstance(path, (str, os.PathLike)):
        raise TypeError(f"`path` must be a str or path-like, got {type(path).__name__}")


def write_observations(obs: Observations, path, *, format: str | None = None) -> None:
    """Write observations to an ECSV or CSV file (overwriting it atomically).

    Parameters
    ----------
    obs : Observations
    path : str or path-like
        Target file; ``.ecsv`` or ``.csv`` unless ``format`` is given.
    format : {"ecsv", "csv"}, optional
        Overrides the extension.

    Raises
    ------
    TypeError
        ``obs`` not Observations, or ``path`` not path-like.
    ValueError
        Unknown ``format`` or extension; a metadata key CSV cannot hold.
    """
    if not isinstance(obs, Observations):
        raise TypeError(f"`obs` must be Observations, got {type(obs).__name__}")
    _check_path(path)
    fmt = resolve_format(path, format)
    cols = _split(obs, _OBS_VECTORS)
    cols = {name: cols[name] for name, _ in OBSERVATION_COLUMNS}
    write_table(path, cols, dict(OBSERVATION_COLUMNS), obs.meta, "observations", fmt)


def read_observations(path, *, format: str | None = None) -> Observations:
    """Read and validate an observations file written by :func:`write_observations` (or by hand).

    Parameters
    ----------
    path : str or path-like
        ``.ecsv`` or ``.csv`` file (see the module docstring for the columns and metadata).
    format : {"ecsv", "csv"}, optional
        Overrides the extension.

    Returns
    -------
    Observations
        Columns converted to SI; ``meta`` is the file's metadata without ``flybyinv_schema`` and
        ``flybyinv_table``, plus ``unit_conversions`` when a unit was converted.

    Raises
    ------
    FileNotFoundError
        ``path`` does not exist.
    ObservationFileError
        Empty or unparseable file; missing ``flybyinv_schema`` (ECSV) or an unsupported one;
        a trajectory file; a missing column; a column with no, an unknown or an incompatible
        unit; a non-numeric column; NaN/inf (column and first row named); ``t`` not strictly
        increasing (first row named); a quaternion off unit norm by more than 1e-6; a negative
        sigma; no data rows.
    ValueError
        Unknown ``format`` or extension.
    """
    _check_path(path)
    columns, meta = read_table(path, OBSERVATION_COLUMNS, "observations", format)
    return Observations(**_join(columns, _OBS_VECTORS), meta=meta)


def write_trajectory(traj: Trajectory, path, *, format: str | None = None) -> None:
    """Write a trajectory to an ECSV (or CSV) file (overwriting it atomically).

    Columns ``t, r_c_*, v_c_*, q_*, omega_*``; metadata ``flybyinv_schema``,
    ``flybyinv_table: trajectory`` and ``traj.meta`` made YAML-safe.

    Raises
    ------
    TypeError
        ``traj`` not a Trajectory, or ``path`` not path-like.
    ValueError
        Unknown ``format`` or extension; quaternions off unit norm by more than 1e-6 (the file
        could not be read back).
    """
    if not isinstance(traj, Trajectory):
        raise TypeError(f"`traj` must be a Trajectory, got {type(traj).__name__}")
    _check_path(path)
    fmt = resolve_format(path, format)
    dev = np.abs(np.linalg.norm(traj.q, axis=1) - 1.0)
    if np.any(dev > QUAT_NORM_TOL):
        raise ValueError(f"`traj.q` is off unit norm by up to {dev.max():.3g} (> "
                         f"{QUAT_NORM_TOL:g}); renormalise before writing")
    cols = _split(traj, _TRAJ_VECTORS)
    cols = {name: cols[name] for name, _ in TRAJECTORY_COLUMNS}
    write_table(path, cols, dict(TRAJECTORY_COLUMNS), traj.meta, "trajectory", fmt)


def read_trajectory(path, *, format: str | None = None) -> Trajectory:
    """Read and validate a trajectory file written by :func:`write_trajectory`.

    Same checks and errors as :func:`read_observations`, for the trajectory columns.
    """
    _check_path(path)
    columns, meta = read_table(path, TRAJECTORY_COLUMNS, "trajectory", format)
    return Trajectory(**_join(columns, _TRAJ_VECTORS), meta=meta)
