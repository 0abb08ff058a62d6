"""Where cells run: in this process, in a local process pool, or on a Dask cluster.

Each executor is driven the same way: :func:`iter_records` takes the cell tasks and
yields each finished record as soon as it is done (in completion order), so the
caller can write it to the checkpoint at once. The same :func:`~.cell.run_cell` runs
every cell wherever it runs, so the records are the same bit for bit.

- ``serial``: one after another in this process (no start-up cost; debugging).
- ``process`` (default): a :class:`concurrent.futures.ProcessPoolExecutor` with the
  ``forkserver`` start method (``spawn`` where there is none), one worker per usable
  core. Workers ignore SIGINT, so Ctrl-C reaches only the parent, which then stops
  them.
- ``dask``: a Dask :class:`~distributed.LocalCluster` on 127.0.0.1 without dashboard
  (``processes=True``, one thread per worker); or, with ``scheduler="tcp://HOST:PORT"``,
  an existing cluster (its workers must be able to import this version of bimodal).

An already running :class:`concurrent.futures.Executor` or :class:`distributed.Client`
may be passed instead of a name; it is used as is and not shut down.
"""

from __future__ import annotations

import concurrent.futures as cf
import contextlib
import logging
import multiprocessing
import os
import signal
import uuid
from collections.abc import Callable, Iterator, Sequence
from typing import Any

from bimodal.model.params import ConfigError
from bimodal.simulation import kernel_work

from .cell import CellTask, run_cell
from .guard import mark_sweep_process, protect_worker

EXECUTORS = ("process", "serial", "dask")


def default_workers() -> int:
    """Usable cores of this process (at least 1)."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:  # not on Linux
        return max(1, os.cpu_count() or 1)


_warm = False


def warm_up() -> None:
    """Import the model and load its compiled core (numba cache) with a 10 ms run, so a
    worker's first cell does not carry that cost in its ``wall_time``. Once per process: a
    worker forked from the warm fork server (:mod:`.worker_preload`) inherits it."""
    global _warm
    if _warm:
        return
    _warm = True
    try:
        from bimodal.analysis.metrics import analyse
        from bimodal.model.params import hopping_preset
        from bimodal.simulation.engine import simulate

        # from the arrays, as cells are analysed: a Dataset would import dask.array (xarray
        # probes for it; 0.2 CPU-s) in a process that never builds one
        analyse(simulate(hopping_preset().replace(**{"sim.duration": 0.01}), arrays=True))
    except Exception:  # the cells themselves will report any real problem
        pass


def prestart(executor: Any) -> None:
    """Start the process pool's fork server now (it imports the model and loads the core,
    about a CPU second), so that it gets ready while this process prepares the cells; a
    no-op for other executors or where there is no fork server."""
    if executor != "process" or "forkserver" not in multiprocessing.get_all_start_methods():
        return
    from multiprocessing import forkserver

    mark_sweep_process()   # before the fork server starts: it dies with this process
    _mp_context()   # sets the preload list
    with _main_not_rerun(), contextlib.suppress(Exception):   # the pool would start it anyway
        forkserver.ensure_running()


def _worker_init() -> None:
    # the parent handles Ctrl-C (keeps finished cells, stops the pool); a worker
    # that died of SIGINT mid-cell would only break the pool
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    # and a parent killed outright (SIGKILL, OOM) takes its workers with it
    protect_worker()
    warm_up()


def _mp_context() -> Any:
    methods = multiprocessing.get_all_start_methods()
    # never 'fork': the parent may hold threads (tqdm, Dask) and numba state
    if "forkserver" not in methods:
        return multiprocessing.get_context("spawn")
    ctx = multiprocessing.get_context("forkserver")
    # the fork server imports the model once and each worker forks from it, instead of
    # every worker importing numpy, numba and xarray anew (takes effect if this process
    # has not started its fork server yet; only adds modules to its preload list)
    # (not "__main__": the workers run only bimodal's functions, _main_not_rerun)
    # and loads the compiled core there once, which every worker then inherits
    ctx.set_forkserver_preload(["bimodal.sweep.guard", "bimodal.simulation.engine",
                                "bimodal.analysis.metrics", "bimodal.sweep.worker_preload"])
    return ctx


@contextlib.contextmanager
def _main_not_rerun() -> Iterator[None]:
    """Start workers without re-running the user's script in them.

    Workers run only bimodal's functions on bimodal's data, so they need nothing of the
    script; but the fork server and spawn import the main script anew in each worker (as
    ``__mp_main__``), where a ``sweep()`` not under ``if __name__ == "__main__":`` would
    start the whole sweep again and break the pool. multiprocessing skips that import for a
    main module whose spec is named ``__main__`` (as for ``python -m package``): the main
    module carries such a spec while workers start, and its own afterwards.
    """
    import importlib.machinery
    import sys

    main = sys.modules.get("__main__")
    if main is None:
        yield
        return
    had, old = hasattr(main, "__spec__"), getattr(main, "__spec__", None)
    main.__spec__ = importlib.machinery.ModuleSpec("__main__", None)
    try:
        yield
    finally:
        if had:
            main.__spec__ = old
        else:
            del main.__spec__


def _counted(fn: Callable, task: Any) -> tuple[Any, kernel_work.KernelWork]:
    """``fn(task)`` in a worker process, with the kernel work it took there (the parent adds
    it to its own count, :mod:`bimodal.simulation.kernel_work`)."""
    before = kernel_work.totals()
    result = fn(task)
    return result, kernel_work.totals() - before


def _credited(item: tuple[Any, kernel_work.KernelWork]) -> Any:
    result, work = item
    kernel_work.credit(work)
    return result


def _each(result: Any) -> list[dict[str, Any]]:
    """The records of a task's result: a :class:`~.cell.CellGroup` gives a list."""
    return result if isinstance(result, list) else [result]


def _iter_serial(tasks: Sequence[Any], fn: Callable = run_cell) -> Iterator[dict[str, Any]]:
    warm_up()
    for t in tasks:
        yield from _each(fn(t))


def _iter_executor(ex: cf.Executor, tasks: Sequence[Any],
                   fn: Callable = run_cell) -> Iterator[dict[str, Any]]:
    futures: list[cf.Future] = []
    try:
        futures = [ex.submit(fn, t) for t in tasks]
        for f in cf.as_completed(futures):
            yield from _each(f.result())
    finally:
        for f in futures:  # no-op for finished ones
            f.cancel()


def _iter_process(tasks: Sequence[Any], max_workers: int | None,
                  fn: Callable = run_cell) -> Iterator[dict[str, Any]]:
    n = max_workers or default_workers()
    mark_sweep_process()
    finished = False
    futures: list[cf.Future] = []
    ex = cf.ProcessPoolExecutor(max_workers=min(n, max(1, len(tasks))),
                                mp_context=_mp_context(), initializer=_worker_init)
    try:
        with _main_not_rerun():  # the pool starts its workers as cells are submitted
            futures = [ex.submit(_counted, fn, t) for t in tasks]
        for f in cf.as_completed(futures):
            yield from _each(_credited(f.result()))
        finished = True
    finally:
        if finished:
            ex.shutdown(wait=True)
        else:
            # interrupted or failed: drop queued cells and stop running ones now
            # instead of waiting up to a whole cell (the checkpoint has the rest)
            for f in futures:
                f.cancel()
            procs = list(getattr(ex, "_processes", {}).values())
            manager = getattr(ex, "_executor_manager_thread", None)
            for p in procs:
                with contextlib.suppress(Exception):
                    p.terminate()
            ex.shutdown(wait=False, cancel_futures=True)
            for p in procs:
                with contextlib.suppress(Exception):
                    p.join(timeout=5)
            # the pool's manager thread closes its wake-up pipe as it sees the workers
            # gone; left running, it races the interpreter's exit hook, which writes to
            # that pipe (Python 3.11: "Bad file descriptor" printed at exit after Ctrl-C)
            if manager is not None:
                manager.join(timeout=5)


def _iter_dask_client(client: Any, tasks: Sequence[Any], fn: Callable = run_cell,
                      counted: bool = False) -> Iterator[dict[str, Any]]:
    """The tasks on a Dask client; ``counted``: its workers are other processes than this
    one, whose kernel work is added to this process's count."""
    from distributed import as_completed

    futures = []
    finished = False
    try:
        with contextlib.suppress(Exception):  # a worker that cannot warm up still runs cells
            client.run(warm_up)
        for rank, t in enumerate(tasks):
            # tasks come longest first; keep that order on the cluster
            args = (_counted, fn, t) if counted else (fn, t)
            futures.append(client.submit(*args, pure=False, priority=len(tasks) - rank,
                                         key=f"bimodal-cell-{t.flat}-{uuid.uuid4().hex}"))
        for f in as_completed(futures):
            yield from _each(_credited(f.result()) if counted else f.result())
        finished = True
    finally:
        if not finished:
            with contextlib.suppress(Exception):
                client.cancel(futures)


def _iter_dask(tasks: Sequence[Any], max_workers: int | None, scheduler: str | None,
               fn: Callable = run_cell) -> Iterator[dict[str, Any]]:
    from distributed import Client, LocalCluster

    if scheduler:
        client = Client(scheduler)
        try:
            yield from _iter_dask_client(client, tasks, fn, counted=True)
        finally:
            client.close()
        return
    n = max_workers or default_workers()
    mark_sweep_process()
    import dask

    # no dashboard and no other HTTP routes: the scheduler would otherwise serve its
    # health/metrics pages on 8787 even with dashboard_address=None
    with dask.config.set({"distributed.scheduler.http.routes": [],
                          "distributed.worker.http.routes": []}), _main_not_rerun():
        cluster = LocalCluster(n_workers=min(n, max(1, len(tasks))), threads_per_worker=1,
                               processes=True, host="127.0.0.1", dashboard_address=None,
                               scheduler_kwargs={"dashboard": False,
                                                 "dashboard_address": "127.0.0.1:0"},
                               # workers ignore Ctrl-C and die with this process
                               preload=["bimodal.sweep.guard"],
                               silence_logs=logging.CRITICAL)  # cancelled keys log errors
    finished = False
    try:
        client = Client(cluster)
        try:
            yield from _iter_dask_client(client, tasks, fn, counted=True)
            finished = True
        finally:
            client.close()
    finally:
        log = logging.getLogger("distributed")
        level = log.level
        if not finished:
            # interrupted: the running cells are abandoned anyway, so stop the worker
            # processes now instead of waiting for each to finish its cell politely
            # (and keep the scheduler from logging the closed connections as tracebacks)
            log.setLevel(logging.CRITICAL)
            for nanny in list(getattr(cluster, "workers", {}).values()):
                with contextlib.suppress(Exception):
                    os.kill(nanny.pid, signal.SIGKILL)
        try:
            cluster.close(timeout=5)
        finally:
            log.setLevel(level)


def check_executor(executor: Any, max_workers: int | None, scheduler: str | None) -> None:
    """Refuse an unknown executor name, a scheduler without Dask or fewer than one worker
    (:class:`~bimodal.model.params.ConfigError`), before anything is started."""
    if isinstance(executor, str):
        kind = "dask" if scheduler else executor
        if kind not in EXECUTORS:
            raise ConfigError(f"executor = {executor!r} is not known: choose one of"
                              f" {', '.join(EXECUTORS)}")
        if scheduler and executor not in ("dask", "process"):
            raise ConfigError("--scheduler needs --executor dask")
    if max_workers is not None and max_workers < 1:
        raise ConfigError(f"workers = {max_workers} is out of range: must be >= 1")


def iter_records(tasks: Sequence[CellTask], executor: str | Any = "process", *,
                 max_workers: int | None = None, scheduler: str | None = None,
                 fn: Callable[[Any], dict[str, Any]] = run_cell) -> Iterator[dict[str, Any]]:
    """Run the tasks and yield each cell's record as it finishes.

    Parameters
    ----------
    tasks : sequence of CellTask
        Cells to run (run in this order where the executor keeps an order).
    executor : {"process", "serial", "dask"} or Executor or distributed.Client
        Where to run them. ``scheduler`` implies ``"dask"``.
    max_workers : int, optional
        Worker processes for ``process`` and a Dask ``LocalCluster`` (default: usable
        cores).
    scheduler : str, optional
        Address of a running Dask scheduler, e.g. ``tcp://10.0.0.5:8786``.
    fn : callable, optional
        What runs each task (default :func:`~.cell.run_cell`); a picklable module-level
        function taking a task with a ``flat`` attribute and returning a JSON-ready dict,
        or a list of them (:func:`~.cell.run_cells` for a :class:`~.cell.CellGroup`).
        ``bimodal identify geometry`` runs its candidates through the same executors.

    Yields
    ------
    dict
        A finished cell's record.

    Notes
    -----
    Close the generator (``contextlib.closing``) to stop early: pools and clusters
    started here are then shut down and their running cells abandoned.
    """
    if not tasks:
        return (r for r in ())  # a generator, so callers can close() it like the others
    if isinstance(executor, str):
        check_executor(executor, max_workers, scheduler)
        kind = "dask" if scheduler else executor
        if kind == "serial":
            return _iter_serial(tasks, fn)
        if kind == "process":
            return _iter_process(tasks, max_workers, fn)
        return _iter_dask(tasks, max_workers, scheduler, fn)
    if hasattr(executor, "scheduler_info") and hasattr(executor, "gather"):
        return _iter_dask_client(executor, tasks, fn)
    if isinstance(executor, cf.Executor):
        return _iter_executor(executor, tasks, fn)
    raise ConfigError(f"executor {executor!r} is neither a name ({', '.join(EXECUTORS)}),"
                      " a concurrent.futures.Executor nor a distributed.Client")
