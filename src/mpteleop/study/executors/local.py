"""The local executor: worker processes on this machine (the default), or this process.

Trials go to a :class:`~concurrent.futures.ProcessPoolExecutor` in chunks of up to four;
each worker loads the compiled kernels once, runs a trial and writes its record itself.
A worker that dies (killed, out of memory) breaks the pool: the trials of its chunk and
of the chunks still queued get a failure record and are run again on resume.
"""

from __future__ import annotations

import multiprocessing
from collections.abc import Callable, Sequence
from concurrent.futures import ProcessPoolExecutor, as_completed
from concurrent.futures.process import BrokenProcessPool
from typing import Any

from mpteleop.study.executors import TrialWork
from mpteleop.study.trial import TrialSpec

__all__ = ["LocalExecutor"]


def _run_chunk(execute, specs: list[TrialSpec], out: str) -> list[dict[str, Any]]:
    return [execute(s, out) for s in specs]


def _chunks(items: list, size: int) -> list[list]:
    return [items[i : i + size] for i in range(0, len(items), size)]


class LocalExecutor:
    """Worker processes on this machine; one worker runs the trials in this process.

    Parameters
    ----------
    workers : int
        Processes, ≥ 1.
    """

    name = "local"

    def __init__(self, workers: int) -> None:
        if workers < 1:
            raise ValueError(f"workers must be >= 1, got {workers}")
        self.workers = int(workers)

    @property
    def n_workers(self) -> int:
        """Worker processes."""
        return self.workers

    def __enter__(self) -> LocalExecutor:
        return self

    def __exit__(self, *exc: object) -> None:
        return None

    def check(self, requires: Sequence[tuple[str, str]]) -> None:
        """Nothing to check: the workers are this interpreter (checked by the preflight)."""

    def run(
        self,
        pending: Sequence[TrialSpec],
        out: str,
        work: TrialWork,
        done: Callable[[list[dict[str, Any]]], None],
    ) -> None:
        """Run ``pending``; ``done`` gets the statuses of each finished chunk."""
        pending = list(pending)
        workers = min(self.workers, max(len(pending), 1))
        if workers <= 1:
            work.warm_up()
            for spec in pending:
                done([work.execute(spec, out)])
            return
        size = max(1, min(4, len(pending) // (workers * 8)))
        executor = ProcessPoolExecutor(max_workers=workers, initializer=work.warm_up)
        try:
            futures = {
                executor.submit(_run_chunk, work.execute, c, out): c for c in _chunks(pending, size)
            }
            for fut in as_completed(futures):
                chunk = futures[fut]
                try:
                    got = fut.result()
                except BrokenProcessPool as exc:  # a worker died (e.g. killed, out of memory)
                    got = [work.crash(s, out, f"worker process died: {exc}") for s in chunk]
                done(got)
        except BaseException:  # interrupted (Ctrl-C) or a bug here: stop the workers now
            for proc in multiprocessing.active_children():
                proc.terminate()  # trials in flight leave no record and are re-run on resume
            executor.shutdown(wait=False, cancel_futures=True)
            raise
        executor.shutdown(wait=True)
