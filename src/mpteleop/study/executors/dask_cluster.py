"""The Dask executor: trials as tasks on a ``dask.distributed`` cluster (the ``dask`` extra).

Without a scheduler address it starts a ``LocalCluster`` of ``workers`` processes with one
thread each on this machine; with one (``tcp://host:8786``) it connects to that cluster
(``dask-scheduler`` / ``dask-worker``, ``SSHCluster``, ``dask-jobqueue``). Either way:

* a task carries one :class:`~mpteleop.study.trial.TrialSpec`; the worker runs the trial
  and sends its record back, and this process writes it, so the workers need no shared
  folder and every trial is recorded once, as it finishes;
* each worker loads the compiled kernels once when it starts (a worker plug-in); Dask's
  nanny starts workers with one BLAS/OpenMP thread (``OMP_NUM_THREADS=1`` …);
* a worker lost mid-trial: the scheduler runs the trial again on another worker (up to
  ``distributed.scheduler.allowed-failures`` times, then the trial gets a failure record);
* before any trial, every worker is asked whether it can import mpteleop and the
  platform's packages; one that cannot fails the study with a message naming the package.
"""

from __future__ import annotations

import logging
from collections.abc import Callable, Sequence
from typing import Any

from mpteleop.study.executors import ExecutorError, TrialWork
from mpteleop.study.trial import TrialSpec

__all__ = ["DaskExecutor", "import_distributed"]


def import_distributed():
    """The ``distributed`` module, or :class:`ExecutorError` naming the extra to install."""
    try:
        import distributed
    except ImportError as exc:
        raise ExecutorError(
            f"the dask executor needs the package {exc.name or 'distributed'!r} "
            "(pip install 'mpteleop[dask]')"
        ) from None
    return distributed


class DaskExecutor:
    """Trials on a Dask cluster: a ``LocalCluster`` here, or the one at ``scheduler``.

    Parameters
    ----------
    workers : int
        Processes of the ``LocalCluster`` (ignored with ``scheduler``).
    scheduler : str, optional
        Address of a running scheduler.
    timeout : float, default=10
        Seconds to wait for the scheduler (and for the ``LocalCluster`` to start).
    """

    name = "dask"

    def __init__(self, workers: int, *, scheduler: str | None = None, timeout: float = 10.0):
        if workers < 1:
            raise ValueError(f"workers must be >= 1, got {workers}")
        if not timeout > 0:
            raise ValueError(f"timeout must be > 0 s, got {timeout}")
        self.workers = int(workers)
        self.scheduler = scheduler
        self.timeout = float(timeout)
        self.client: Any = None
        self.cluster: Any = None
        self._warm = False

    # ------------------------------------------------------------------ lifetime
    def __enter__(self) -> DaskExecutor:
        self.start()
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def start(self) -> None:
        """Start the ``LocalCluster`` or connect to the scheduler (idempotent)."""
        if self.client is not None:
            return
        distributed = import_distributed()
        if self.scheduler is None:
            self.cluster = distributed.LocalCluster(
                n_workers=self.workers,
                threads_per_worker=1,
                processes=True,
                dashboard_address=":0",  # any free port: never clash with a running cluster
                silence_logs=logging.ERROR,
            )
            try:
                self.client = distributed.Client(self.cluster, timeout=self.timeout)
            except BaseException:
                self.cluster.close()
                self.cluster = None
                raise
        else:
            try:
                self.client = distributed.Client(self.scheduler, timeout=self.timeout)
            except (OSError, TimeoutError, ValueError) as exc:
                raise ExecutorError(
                    f"cannot reach the dask scheduler at {self.scheduler!r} within "
                    f"{self.timeout:g} s ({type(exc).__name__}: {exc})"
                ) from None
        self._warm = False

    def close(self) -> None:
        """Close the client, and the ``LocalCluster`` if this executor started it."""
        client, cluster = self.client, self.cluster
        self.client = self.cluster = None
        if client is not None:
            client.close()
        if cluster is not None:
            cluster.close()

    @property
    def n_workers(self) -> int:
        """Workers the scheduler knows now (the requested number before the start)."""
        if self.client is None:
            return self.workers
        return len(self.client.scheduler_info(n_workers=-1).get("workers", {})) or self.workers

    # ------------------------------------------------------------------ checks
    def check(self, requires: Sequence[tuple[str, str]]) -> None:
        """Ask every worker whether it can import mpteleop and each ``(module, extra)``.

        Raises
        ------
        ExecutorError
            Naming the worker, the missing package and the extra that brings it; or when
            the scheduler has no worker within the timeout.
        """
        import cloudpickle

        from mpteleop.study.executors import _worker_check

        self.start()
        try:
            self.client.wait_for_workers(1, timeout=self.timeout)
        except TimeoutError:
            raise ExecutorError(
                f"the dask scheduler at {self.client.scheduler.address!r} has no worker "
                f"(waited {self.timeout:g} s); start some with `dask worker ADDRESS --nthreads 1`"
            ) from None
        modules = {"mpteleop": "", **{m: extra for m, extra in requires}}
        cloudpickle.register_pickle_by_value(_worker_check)  # the workers need no mpteleop
        try:
            answers = self.client.run(_worker_check.missing_modules, list(modules))
        finally:
            cloudpickle.unregister_pickle_by_value(_worker_check)
        for worker, missing in sorted(answers.items()):
            if missing:
                name = missing[0]
                hint = (
                    f"pip install 'mpteleop[{modules[name]}]'"
                    if modules[name]
                    else ("pip install mpteleop")
                )
                raise ExecutorError(
                    f"dask worker {worker} cannot import {name!r} ({hint} on the workers)"
                )

    # ------------------------------------------------------------------ running
    def run(
        self,
        pending: Sequence[TrialSpec],
        out: str,
        work: TrialWork,
        done: Callable[[list[dict[str, Any]]], None],
    ) -> None:
        """Submit one task per trial; write each record here as its task finishes."""
        distributed = import_distributed()
        self.start()
        client = self.client
        if not self._warm:  # after check(): the plug-in needs mpteleop on the workers
            client.register_plugin(_warm_up_plugin(distributed, work.warm_up), name="mpteleop")
            self._warm = True
        futures = {
            client.submit(work.record, spec, pure=False, key=f"trial-{spec.trial_id}-{i}"): spec
            for i, spec in enumerate(pending)
        }
        try:
            for fut in distributed.as_completed(list(futures)):
                spec = futures.pop(fut)
                try:
                    record = fut.result()
                except distributed.KilledWorker as exc:
                    status = work.crash(spec, out, f"dask workers died running it: {exc}")
                except Exception as exc:  # noqa: BLE001 - e.g. a worker that cannot unpickle
                    status = work.crash(spec, out, f"dask task failed: {type(exc).__name__}: {exc}")
                else:
                    status = work.write(spec, record, out)
                fut.release()
                done([status])
        except BaseException:  # interrupted: trials in flight leave no record
            client.cancel(list(futures), force=True)
            raise


def _warm_up_plugin(distributed, warm_up: Callable[[], None]):
    """A worker plug-in that loads the compiled kernels once, when each worker starts."""

    class WarmUp(distributed.WorkerPlugin):
        idempotent = True

        def setup(self, worker) -> None:
            warm_up()

    return WarmUp()
