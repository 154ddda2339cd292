"""Save and load a teleoperation run (the loop's per-step diagnostics) as ``.npz``.

File layout (all arrays, no pickle): ``t`` (T,), ``raw``/``stick``/``action`` (T, q),
``index``/``n_candidates`` (T,), flags (T,) bool, ``belief_mean``/``belief_var`` (T, q)
(NaN where the policy gave none), ``belief_<d>`` (T, N_d) per dimension d (NaN rows where
there was no belief), ``grid_<d>`` (N_d,) physical grid values, ``names`` (q,) str.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from mpteleop.actions import ActionSpace
from mpteleop.teleop import StepRecord, records_to_arrays

FORMAT_VERSION = 1


def run_arrays(records: list[StepRecord], space: ActionSpace) -> dict[str, np.ndarray]:
    """Step records of a run over ``space`` as the arrays of the file layout."""
    records = list(records)
    q = space.ndim
    out = records_to_arrays(records, q)
    n_steps = len(records)
    mean = np.full((n_steps, q), np.nan)
    var = np.full((n_steps, q), np.nan)
    beliefs = [np.full((n_steps, g.n), np.nan) for g in space.grids]
    for k, rec in enumerate(records):
        info = rec.info
        if "belief_mean" in info:
            mean[k], var[k] = info["belief_mean"], info["belief_var"]
        for d, b in enumerate(info.get("belief", [])):
            beliefs[d][k] = b
    out["belief_mean"], out["belief_var"] = mean, var
    for d, g in enumerate(space.grids):
        out[f"belief_{d}"] = beliefs[d]
        out[f"grid_{d}"] = g.values
    out["names"] = np.array(space.names)
    out["format_version"] = np.array(FORMAT_VERSION)
    return out


def save_run(records: list[StepRecord], space: ActionSpace, path: str | Path) -> Path:
    """Write the step records of a run over ``space`` to ``path`` (.npz)."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    np.savez_compressed(path, **run_arrays(records, space))
    return path


def load_run(path: str | Path) -> dict[str, np.ndarray]:
    """Read a run written by :func:`save_run`; ValueError if it is not one."""
    path = Path(path)
    try:
        with np.load(path, allow_pickle=False) as data:
            run = {k: data[k] for k in data.files}
    except (OSError, ValueError, EOFError) as exc:
        raise ValueError(f"{path}: not a readable run file ({exc})") from None
    missing = [k for k in ("t", "index", "n_candidates", "names", "format_version") if k not in run]
    if missing:
        raise ValueError(f"{path}: not a run file, missing {missing}")
    if int(run["format_version"]) != FORMAT_VERSION:
        raise ValueError(f"{path}: unsupported run format {int(run['format_version'])}")
    return run
