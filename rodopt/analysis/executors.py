"""Where the chunks of a sweep run: in this process, in a pool of local processes
(``concurrent.futures.ProcessPoolExecutor``), or on a Dask cluster (a
``distributed.Client``'s ``concurrent.futures`` executor).  All three are driven
through the ``concurrent.futures`` interface; this module only opens them, tells a lost
worker from an error, and closes them, or lends them (``LocalPool``: local processes
kept for several sweeps).  ``concurrent.futures.process`` and ``distributed`` load when
a sweep opens a runner, not at ``import rodopt``.

A pool of local processes is created with the platform's default start method (fork on
Linux with Python < 3.14): the workers inherit the NLPs the sweep's driver has built
(and freeze them out of their garbage collector, see ``_worker_init``).
With spawn or forkserver (macOS, Windows, Python ≥ 3.14), a script that calls
``rodopt.sweep`` must guard it with ``if __name__ == "__main__":``.  Workers ignore
SIGINT: Ctrl-C interrupts the driver, which stops them.
"""
from __future__ import annotations

import concurrent.futures as cf
import gc
import os
import pickle
import signal
import time
from typing import Any, Callable, Optional

#: chunks kept queued per worker, so that none waits for the driver
QUEUED_PER_WORKER = 2
#: seconds to wait for a Dask scheduler given by address, and for its first worker
CONNECT_TIMEOUT = 10
#: a Dask sweep whose cluster has had no worker for this many seconds stops, incomplete
#: and resumable (Dask keeps the tasks for workers that may never come)
WORKERLESS_SECONDS = 60.0
#: how often the driver looks at the cluster while no chunk finishes, seconds
POLL_SECONDS = 1.0
#: overhead of a task, seconds (measured by benchmarks/sweep_scaling.py on 2 cores:
#: 1.4 ms for a local process pool, 9–10 ms for a Dask LocalCluster); sizes the chunks
TASK_SECONDS = {"inline": 0.0, "processes": 0.0015, "dask": 0.010}


class InlineExecutor(cf.Executor):
    """Runs each task at ``submit``, in this process (``workers=1``): no pickling, so a
    lambda or a closure is a valid ``make_scene``.  ``KeyboardInterrupt`` propagates."""

    def submit(self, fn, /, *args, **kwargs):
        future = cf.Future()
        try:
            future.set_result(fn(*args, **kwargs))
        except Exception as exc:  # noqa: BLE001 - delivered through the future, as a pool would
            future.set_exception(exc)
        return future


def _worker_init() -> None:
    """Runs in each pool worker: Ctrl-C is the driver's to handle; and what the worker
    inherited from a forked driver is frozen out of its garbage collector, whose passes
    would otherwise write to, and so copy, the driver's memory page by page (measured: a
    point 10–15 % slower in a forked worker than in the driver without this)."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    gc.freeze()
    from .chunks import hold_blas_limit
    hold_blas_limit()


class LocalPool:
    """Local worker processes kept for several sweeps: ``sweep(..., workers=pool)``.

    A sweep given ``workers=K`` starts its own pool and stops it at the end.  Each of its
    workers then pays for its fork once: the first chunk of a worker ran 3× slower on
    this project's 2-core VM (≈ 0.1 s a worker: the inherited memory copied page by page
    as it is first written), a quarter of a 1000-point planar sweep.  A ``LocalPool``
    pays that once for all the sweeps it runs, and its workers keep the NLPs they built
    or inherited.

    The workers are forked when the first sweep submits its first chunk (after that
    sweep has built its NLPs, which they inherit) and see this process as it was then:
    a ``make_scene`` defined later in ``__main__`` (a notebook) is not found in them —
    make the pool after defining the functions it will run.  NLPs of a structure the
    first sweep did not build are built by each worker for itself.

    Parameters
    ----------
    workers : int, optional
        Processes (default: every core this process may use), at least 2.

    Examples
    --------
    >>> with rodopt.LocalPool(2) as pool:                        # doctest: +SKIP
    ...     a = rodopt.sweep(make, {"alpha": np.linspace(0.1, 10, 1000)}, 16, workers=pool)
    ...     b = rodopt.sweep(make, {"alpha": np.linspace(10, 20, 1000)}, 16, workers=pool)
    """

    def __init__(self, workers: Optional[int] = None) -> None:
        workers = local_cores() if workers is None else workers
        if isinstance(workers, bool) or not isinstance(workers, int) or workers < 2:
            raise ValueError(f"LocalPool: workers must be an integer >= 2, got {workers!r}")
        self.workers = workers
        self._executor: Optional[cf.ProcessPoolExecutor] = None
        self.closed = False

    @property
    def executor(self) -> cf.ProcessPoolExecutor:
        """The pool's executor; a new one if it is broken (a killed worker) or was stopped
        (an interrupted sweep); ``ValueError`` once the pool is closed."""
        if self.closed:
            raise ValueError("workers: this LocalPool is closed; make a new one")
        ex = self._executor
        if ex is None or getattr(ex, "_broken", False) or getattr(ex, "_shutdown_thread", False):
            self._executor = ex = cf.ProcessPoolExecutor(max_workers=self.workers, initializer=_worker_init)
        return ex

    def replace(self) -> cf.ProcessPoolExecutor:
        """A new executor in place of a broken one (whose workers the executor has already
        terminated: waiting for them only reaps them, so that none outlives the pool)."""
        if self._executor is not None:
            self._executor.shutdown(wait=True, cancel_futures=True)
            self._executor = None
        return self.executor

    def close(self) -> None:
        """Stop the workers; the pool cannot be used again."""
        self.closed = True
        if self._executor is not None:
            self._executor.shutdown(wait=True)
            self._executor = None

    def __enter__(self) -> "LocalPool":
        return self

    def __exit__(self, *exc) -> None:
        self.close()


def local_cores() -> int:
    """The cores this process may run on."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:  # pragma: no cover - not Linux
        return max(1, os.cpu_count() or 1)


def is_dask_client(obj) -> bool:
    """Whether ``obj`` looks like a ``distributed.Client`` (duck-typed: distributed need
    not be installed to run a local sweep)."""
    return hasattr(obj, "get_executor") and hasattr(obj, "nthreads") and hasattr(obj, "submit")


class Runner:
    """An executor with what the sweep needs around it.

    Attributes
    ----------
    kind : str
        ``"inline"``, ``"processes"`` or ``"dask"``.
    workers : int
        Tasks that run at once.
    window : int
        Tasks kept submitted at once.
    generation : int
        Incremented when a broken process pool is replaced.
    task_seconds : float
        Overhead of a task (``TASK_SECONDS``).
    stall_reason : callable or None
        Called while no chunk finishes (every ``POLL_SECONDS``): why the sweep cannot go
        on (a message), or None; its ``progressed()``, if it has one, when a chunk
        finishes.  None for local runners (a broken pool is replaced).
    """

    def __init__(self, kind: str, workers: int, make: Callable[[], cf.Executor],
                 close: Optional[Callable[[], None]] = None, description: str = "",
                 owned: bool = True, replace: Optional[Callable[[], cf.Executor]] = None,
                 stall_reason: Optional[Callable[[], Optional[str]]] = None) -> None:
        self.kind, self.workers, self._make, self._close = kind, workers, make, close
        self.stall_reason = stall_reason
        self._owned, self._replace = owned, replace or make
        self.submitted = False  # whether a task went to the executor (abort has workers to stop)
        self.window = 1 if kind == "inline" else QUEUED_PER_WORKER * workers
        self.generation = 0
        self.task_seconds = TASK_SECONDS[kind]
        self.description = description or kind
        self.executor = make()

    def submit(self, fn, arg) -> tuple:
        """``(future, generation)`` of ``fn(arg)``; a pool found broken here (a worker
        died since the last task finished) is replaced first."""
        self.submitted = True
        try:
            return self.executor.submit(fn, arg), self.generation
        except Exception as exc:  # noqa: BLE001 - BrokenProcessPool, imported lazily
            if not self.lost(exc, self.generation):
                raise
            return self.executor.submit(fn, arg), self.generation

    def lost(self, exc: BaseException, generation: int) -> bool:
        """Whether ``exc`` (a task's exception) says the worker was lost rather than the
        task failing; a broken process pool is replaced (once per generation)."""
        from concurrent.futures.process import BrokenProcessPool
        if isinstance(exc, BrokenProcessPool):
            if generation == self.generation:
                if self._owned:
                    self.executor.shutdown(wait=False, cancel_futures=True)
                self.executor = self._replace()
                self.generation += 1
            return True
        return type(exc).__name__ in ("KilledWorker", "CommClosedError", "CancelledError")

    def abort(self) -> None:
        """Stop now (interrupt): queued tasks cancelled, running local workers killed.  A
        borrowed ``LocalPool`` to which no task went (the sweep's input was refused) is
        left running."""
        if not self._owned and not self.submitted:
            return
        ex = self.executor
        if isinstance(ex, cf.ProcessPoolExecutor):
            kill = getattr(ex, "terminate_workers", None)  # Python >= 3.14
            procs = list((getattr(ex, "_processes", None) or {}).values())  # before shutdown drops it
            ex.shutdown(wait=False, cancel_futures=True)
            if kill is not None:
                kill()
            else:
                for proc in procs:
                    proc.terminate()
                for proc in procs:
                    proc.join(timeout=2)
                    if proc.is_alive():
                        proc.kill()
                        proc.join(timeout=2)
        else:
            ex.shutdown(wait=False)

    def close(self) -> None:
        if self._owned:  # a LocalPool's executor stays for its next sweep
            self.executor.shutdown(wait=True)
        self.close_client()

    def close_client(self) -> None:
        """Close what the runner opened (a Dask client it connected; never the user's)."""
        if self._close is not None:
            self._close()
            self._close = None


def check_picklable(what: str, obj: Any, kind: str) -> None:
    """``ValueError`` if ``obj`` cannot be sent to the workers of ``kind``."""
    if kind == "inline":
        return
    if kind == "dask":
        try:
            import cloudpickle
            cloudpickle.dumps(obj)
            return
        except Exception as exc:  # noqa: BLE001
            raise ValueError(f"{what} cannot be sent to the Dask workers: {exc}") from None
    try:
        pickle.dumps(obj)
    except Exception as exc:  # noqa: BLE001 - pickle raises several types
        raise ValueError(f"{what} cannot be sent to worker processes ({type(exc).__name__}: {exc}); "
                         "use a module-level function or a functools.partial of one, "
                         "or workers=1 to run in this process") from None


def open_runner(workers: Optional[int] = None, scheduler=None) -> Runner:
    """The runner of a sweep.

    Parameters
    ----------
    workers : int or LocalPool, optional
        Local worker processes (default: every core this process may use); 1 runs in
        this process; a ``LocalPool`` lends its processes (kept after the sweep).
    scheduler : str or distributed.Client, optional
        A Dask scheduler's address (``"tcp://host:8786"``; the client is closed with the
        runner) or a ``Client`` (left open).  Excludes ``workers``.
    """
    if scheduler is not None:
        if workers is not None:
            raise ValueError("give workers (local processes) or scheduler (Dask), not both")
        return _dask_runner(scheduler)
    if isinstance(workers, LocalPool):
        return Runner("processes", workers.workers, lambda: workers.executor, owned=False,
                      replace=workers.replace, description=f"{workers.workers} local processes (a LocalPool)")
    if workers is None:
        workers = local_cores()
    if isinstance(workers, bool) or not isinstance(workers, int) or workers < 1:
        raise ValueError(f"workers must be an integer >= 1, got {workers!r}")
    if workers == 1:
        return Runner("inline", 1, InlineExecutor, description="this process")
    return Runner("processes", workers,
                  lambda: cf.ProcessPoolExecutor(max_workers=workers, initializer=_worker_init),
                  description=f"{workers} local processes")


def _dask_runner(scheduler) -> Runner:
    owned = None
    if isinstance(scheduler, str):
        try:
            from distributed import Client
        except ImportError:
            raise ImportError("scheduler: a Dask cluster needs dask.distributed: "
                              "pip install 'rodopt[sweep]'") from None
        try:
            owned = Client(scheduler, timeout=CONNECT_TIMEOUT, set_as_default=False)
        except (OSError, TimeoutError, ValueError) as exc:
            raise ValueError(f"scheduler {scheduler!r}: cannot connect: {exc}") from None
        client = owned
    elif is_dask_client(scheduler):
        client = scheduler
    else:
        raise ValueError(f"scheduler must be an address ('tcp://host:8786') or a distributed.Client, "
                         f"got {type(scheduler).__name__}")
    where = getattr(getattr(client, "scheduler", None), "address", None) or str(scheduler)
    if not client.nthreads():  # a scheduler without workers would leave the sweep waiting for ever
        try:
            client.wait_for_workers(1, timeout=CONNECT_TIMEOUT)
        except TimeoutError:
            if owned is not None:
                owned.close()
            raise ValueError(f"scheduler {where}: no worker joined within {CONNECT_TIMEOUT} s "
                             "(start `dask worker` processes in rodopt's environment)") from None
    threads = sum(client.nthreads().values()) or 1
    return Runner("dask", threads, lambda: client.get_executor(pure=False),
                  close=owned.close if owned is not None else None,
                  description=f"Dask at {where} ({threads} threads)", stall_reason=Workerless(client, where))


class Workerless:
    """The ``Runner.stall_reason`` check of a Dask cluster: a message once it has had no
    worker for ``WORKERLESS_SECONDS`` (all of them died or left and none came back).  The
    driver calls it while no chunk finishes (every ``POLL_SECONDS``) and calls
    ``progressed`` when a worker ran one (not for a chunk lost with its worker), which
    starts the count again.

    Parameters
    ----------
    client : distributed.Client
    where : str
        The scheduler's address, for the message.
    clock : callable
        Seconds, monotonic (a test's fake clock).
    """

    def __init__(self, client, where: str, clock: Callable[[], float] = time.monotonic) -> None:
        self.client, self.where, self.clock = client, where, clock
        self.since: Optional[float] = None  # when the current stretch without workers began

    def progressed(self) -> None:
        """A worker ran a chunk (it finished, or failed other than by losing its worker):
        the cluster had a worker."""
        self.since = None

    def __call__(self) -> Optional[str]:
        try:
            alive = bool(self.client.nthreads())
        except Exception:  # noqa: BLE001 - the scheduler itself is gone: as no worker
            alive = False
        now = self.clock()  # when the answer came: a slow answer does not shorten the stretch
        if alive:
            self.since = None
            return None
        self.since = now if self.since is None else self.since
        if now - self.since < WORKERLESS_SECONDS:
            return None
        return f"the Dask cluster at {self.where} has had no worker for {WORKERLESS_SECONDS:g} s"
