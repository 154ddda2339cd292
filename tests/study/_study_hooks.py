"""Test-only plug-in operators for the study tests (``"_study_hooks:<name>"``)."""

from __future__ import annotations

import numpy as np


class RaisingOperator:
    """Gives a few readings, then raises: a trial that fails mid-flight."""

    def __init__(self, after: int = 5) -> None:
        self.after = after

    def reset(self, *, seed=None) -> None:
        self.n = 0

    def act(self, t, state):
        self.n += 1
        if self.n > self.after:
            raise RuntimeError("injected operator failure")
        return np.zeros(1)


class NoiseOperator:
    """Pure seeded noise, independent of the vehicle: its readings show its random stream."""

    def reset(self, *, seed=None) -> None:
        self.rng = np.random.default_rng(seed)

    def act(self, t, state):
        return np.clip(self.rng.normal(0.0, 0.2, 1), -1.0, 1.0)


def raising_operator(scenario):
    return RaisingOperator()


def noise_operator(scenario):
    return NoiseOperator()


def broken_factory(scenario):
    raise RuntimeError("cannot build this operator")


def killing_operator(scenario):
    """Kills its dask worker the first time (marker file ``$MPTELEOP_TEST_KILL_MARKER``).

    Built in the middle of a trial (after the library), so the worker dies mid-trial; outside
    a dask worker (the preflight) and after the first kill it is a :class:`NoiseOperator`.
    """
    import os
    import signal

    marker = os.environ.get("MPTELEOP_TEST_KILL_MARKER")
    try:
        from distributed import get_worker

        get_worker()
        in_worker = True
    except (ImportError, ValueError):
        in_worker = False
    if in_worker and marker and not os.path.exists(marker):
        with open(marker, "w") as f:
            f.write(str(os.getpid()))
        os.kill(os.getpid(), signal.SIGKILL)
    return NoiseOperator()
