"""The files of a simulation: written all-or-nothing, never mixed with another run's.

:func:`write_simulation` writes into a temporary folder beside the output folder and moves the
files into place only when all are complete; :func:`check_output_folder` refuses, before any
computation, a folder that cannot take them (issue 16, item 6).
"""

from __future__ import annotations

import errno
import json
import os
import shutil
import tempfile
from pathlib import Path

from .._values import json_default
from ..observe import write_observations, write_trajectory
from .schema import check_track_file_names, track_file_name

FILES = {"trajectory": "trajectory.ecsv", "observations": "observations.ecsv",
         "truth": "truth.json"}
"""What :func:`write_simulation` writes, by role."""


def check_output_folder(out: Path) -> None:
    """Raise OSError, before any computation, when ``out`` cannot take a simulation: a file in
    its place, or a folder (or the nearest existing parent) that cannot be written."""
    if out.exists() and not out.is_dir():
        raise FileExistsError(f"output folder {out} exists and is not a folder")
    parent = out.parent.absolute()
    while not parent.exists() and parent != parent.parent:
        parent = parent.parent
    for folder in (parent,) + ((out,) if out.exists() else ()):
        if not os.access(folder, os.W_OK | os.X_OK):
            raise PermissionError(errno.EACCES, f"cannot write the output folder {out}: "
                                  f"{folder} is read-only")


def write_simulation(sim, out_dir: str | Path) -> dict:
    """Write ``trajectory.ecsv``, ``observations.ecsv``, ``truth.json`` and, with a tracking
    plan, ``observations_<track>.ecsv`` per track (passes in the ``segments`` metadata) of
    ``sim`` (a :class:`~flybyinv.scenarios.simulate.Simulation`); return the paths.

    All-or-nothing: the files are written into a temporary folder next to ``out_dir`` and moved
    into place only when all of them are complete (the folder renamed when ``out_dir`` does not
    exist yet), so a failure while writing leaves ``out_dir`` as it was.

    Outputs never mix runs: a rerun into a used folder removes the previous run's outputs that
    this run does not write (its track files, known from its ``truth.json``) and replaces the
    others; files that no run wrote (the user's notes, plots) are left alone. The previous
    ``truth.json`` goes first and the new one comes last, so a folder holding a ``truth.json``
    holds exactly the files of the run it describes (an interrupted swap leaves none).
    """
    out = Path(out_dir)
    if out.exists() and not out.is_dir():
        raise FileExistsError(f"output folder {out} exists and is not a folder")
    check_track_file_names(list(sim.tracks or {}), "simulate")
    out.parent.mkdir(parents=True, exist_ok=True)
    truth_text = json.dumps(sim.truth(), indent=2, default=json_default)
    files = dict(FILES)
    for name in sim.tracks or {}:
        files[f"observations_{name}"] = track_file_name(name)
    tmp = Path(tempfile.mkdtemp(prefix=f".{out.name}.tmp-", dir=out.parent))
    try:
        umask = os.umask(0)
        os.umask(umask)
        os.chmod(tmp, 0o777 & ~umask)  # mkdtemp makes it 0700; the folder is the user's output
        write_trajectory(sim.trajectory, tmp / FILES["trajectory"])
        write_observations(sim.observations, tmp / FILES["observations"])
        for name, obs in (sim.tracks or {}).items():
            write_observations(obs, tmp / files[f"observations_{name}"])
        from .measured import write_measurement_files  # ADES, ECSV, SPK of measured plans
        files.update(write_measurement_files(sim, tmp))
        (tmp / FILES["truth"]).write_text(truth_text)
        if not out.exists():
            os.replace(tmp, out)
        else:
            stale = previous_outputs(out) - set(files.values())
            (out / FILES["truth"]).unlink(missing_ok=True)  # the old run is no longer whole
            for name in sorted(stale):
                (out / name).unlink(missing_ok=True)
            for name in files.values():
                if name != FILES["truth"]:
                    os.replace(tmp / name, out / name)
            os.replace(tmp / FILES["truth"], out / FILES["truth"])  # last: the run is whole
            tmp.rmdir()
    except BaseException as exc:
        shutil.rmtree(tmp, ignore_errors=True)
        if isinstance(exc, OSError) and exc.filename is None:  # e.g. a full disk: name it
            raise OSError(exc.errno, f"cannot write the simulation into {out} "
                          f"({exc.strerror or exc})") from None
        raise
    return {role: out / name for role, name in files.items()}


def previous_outputs(out: Path) -> set:
    """File names a previous :func:`write_simulation` wrote into ``out``: the fixed ones and the
    track files its ``truth.json`` lists (none when it has no readable ``truth.json``)."""
    from .measured import IMAGES_FILE, LIGHTCURVE_FILE, MEASUREMENTS_FILE, SPK_FILE

    names = set(FILES.values()) | {MEASUREMENTS_FILE, SPK_FILE, LIGHTCURVE_FILE, IMAGES_FILE}
    try:
        tracks = json.loads((out / FILES["truth"]).read_text()).get("tracks") or {}
    except (OSError, ValueError, AttributeError):
        return names
    if isinstance(tracks, dict):
        names |= {track_file_name(str(k)) for k in tracks}
    return names
