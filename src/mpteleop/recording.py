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
from mpteleop.validators import read_npz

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


_FLAGS = ("new_input", "no_reading", "invalid", "clamped", "rate_limited", "stale", "switched")


def load_run(path: str | Path) -> dict[str, np.ndarray]:
    """Read a run written by :func:`save_run`.

    Every entry of the layout is checked (present, dtype, shape consistent with ``t`` and
    ``names``, ``t`` finite and non-decreasing, grids finite).

    Raises
    ------
    ValueError
        If the file is not a readable ``.npz`` archive or not a valid run; the message
        names the file and the field.
    OSError
        If the file cannot be opened (missing, a folder, no permission).
    """
    path = Path(path)
    run = read_npz(path, "run file")
    _check_run(path, run)
    return run


def _check_run(path: Path, run: dict[str, np.ndarray]) -> None:
    def fail(key: str, what: str):
        raise ValueError(f"{path}: not a valid run file: field {key!r}: {what}")

    def get(key: str, kinds: str, shape: tuple) -> np.ndarray:
        if key not in run:
            fail(key, "missing")
        a = run[key]
        if a.dtype.kind not in kinds:
            fail(key, f"dtype {a.dtype} (expected kind {kinds!r})")
        if a.shape != shape:
            fail(key, f"shape {a.shape} (expected {shape})")
        return a

    missing = [k for k in ("t", "index", "n_candidates", "names", "format_version") if k not in run]
    if missing:
        raise ValueError(f"{path}: not a run file, missing {missing}")
    version = get("format_version", "iu", ())
    if int(version) != FORMAT_VERSION:
        raise ValueError(f"{path}: unsupported run format {int(version)}")
    names = run["names"]
    if names.dtype.kind != "U" or names.ndim != 1 or names.size == 0:
        fail("names", f"expected a 1-D array of axis names, got {names.dtype} {names.shape}")
    q = names.size
    t = run["t"]
    if t.ndim != 1:
        fail("t", f"shape {t.shape} (expected (T,))")
    n = t.shape[0]
    t = get("t", "f", (n,))
    if not np.all(np.isfinite(t)) or np.any(np.diff(t) < 0):
        fail("t", "times must be finite and non-decreasing")
    for key in ("raw", "stick", "action", "belief_mean", "belief_var"):
        get(key, "f", (n, q))
    get("index", "iu", (n,))
    get("n_candidates", "iu", (n,))
    for flag in _FLAGS:
        get(flag, "b", (n,))
    for d in range(q):
        grid = run.get(f"grid_{d}")
        if grid is None or grid.ndim != 1 or grid.size == 0:
            fail(f"grid_{d}", "missing or not a non-empty 1-D array")
        grid = get(f"grid_{d}", "f", grid.shape)
        if not np.all(np.isfinite(grid)):
            fail(f"grid_{d}", "grid values must be finite")
        get(f"belief_{d}", "f", (n, grid.size))
