"""Where a study's trials run: local processes (the default) or a Dask cluster.

An :class:`Executor` runs pending trials and reports each one as it finishes; the runner
(:mod:`mpteleop.study.runner`) owns planning, records, resume and the report, so results,
records and resume are the same whatever the executor. Tasks carry trial specs only.

- :class:`~mpteleop.study.executors.local.LocalExecutor`: worker processes on this machine
  (``concurrent.futures``), or this process with one worker.
- :class:`~mpteleop.study.executors.dask_cluster.DaskExecutor`: a ``dask.distributed``
  cluster, a ``LocalCluster`` started here or an existing one by its scheduler's address
  (the ``dask`` extra).
"""

from __future__ import annotations

import os
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any, Protocol

from mpteleop.study.trial import TrialSpec

__all__ = [
    "EXECUTORS",
    "Executor",
    "ExecutorError",
    "TrialWork",
    "make_executor",
]

#: Executor names of ``--executor``.
EXECUTORS = ("local", "dask")


class ExecutorError(OSError):
    """An executor cannot run trials: an unreachable scheduler, a worker without a package."""


@dataclass(frozen=True)
class TrialWork:
    """What an executor does with a trial (the runner's functions, looked up per study).

    Attributes
    ----------
    execute : callable (TrialSpec, str) -> dict
        Run a trial and write its record into the output folder; returns a short status
        (``ok``, ``trial_id`` …). Run where the output folder is (local workers).
    record : callable (TrialSpec) -> dict
        Run a trial and return its record without writing it (remote workers).
    write : callable (TrialSpec, dict, str) -> dict
        Write a record returned by ``record``; returns its status.
    crash : callable (TrialSpec, str, str) -> dict
        Record that a trial could not finish (its worker died), unless it has a record.
    warm_up : callable () -> None
        Load the compiled kernels in a worker before its first trial.
    """

    execute: Callable[[TrialSpec, str], dict[str, Any]]
    record: Callable[[TrialSpec], dict[str, Any]]
    write: Callable[[TrialSpec, dict[str, Any], str], dict[str, Any]]
    crash: Callable[[TrialSpec, str, str], dict[str, Any]]
    warm_up: Callable[[], None]


class Executor(Protocol):
    """Runs trials; a context manager (what it started is stopped on exit)."""

    name: str

    @property
    def n_workers(self) -> int:
        """Workers that run trials at once."""
        ...

    def check(self, requires: Sequence[tuple[str, str]]) -> None:
        """Raise :class:`ExecutorError` if a worker cannot import a ``(module, extra)``."""
        ...

    def run(
        self,
        pending: Sequence[TrialSpec],
        out: str,
        work: TrialWork,
        done: Callable[[list[dict[str, Any]]], None],
    ) -> None:
        """Run ``pending``; call ``done`` with the statuses of each batch as it finishes."""
        ...

    def __enter__(self) -> Executor: ...

    def __exit__(self, *exc: object) -> None: ...


def make_executor(
    name: str = "local",
    *,
    workers: int | None = None,
    scheduler: str | None = None,
    timeout: float = 10.0,
) -> Executor:
    """The executor ``name`` (see :data:`EXECUTORS`), not yet started.

    Parameters
    ----------
    name : {"local", "dask"}
    workers : int, optional
        Local worker processes (default ``os.cpu_count()``); with ``dask`` and no
        ``scheduler``, the processes of the ``LocalCluster``.
    scheduler : str, optional
        Address of a running Dask scheduler (``tcp://host:8786``); implies ``dask``.
    timeout : float, default=10
        Seconds to wait for the scheduler.

    Raises
    ------
    ValueError
        For an unknown name, or a scheduler with the local executor.
    """
    n = workers or (os.cpu_count() or 1)
    if name == "local":
        if scheduler is not None:
            raise ValueError("--scheduler needs --executor dask")
        from mpteleop.study.executors.local import LocalExecutor

        return LocalExecutor(n)
    if name == "dask":
        from mpteleop.study.executors.dask_cluster import DaskExecutor

        return DaskExecutor(n, scheduler=scheduler, timeout=timeout)
    raise ValueError(f"unknown executor {name!r}; valid: {', '.join(EXECUTORS)}")
