"""Where the cases of a sweep run: the executor interface and the local process pool.

An :class:`Executor` maps a picklable function over items and yields each :class:`Outcome` as it
finishes, in completion order. A case that raises, runs past ``timeout_s`` or whose worker dies (a
crash in compiled code, the OOM killer) comes back as an outcome with a :class:`TaskFailure`, never
as an exception: the other cases go on.

The timeout has two layers. In the worker, :func:`call_with_timeout` arms an alarm when the case
starts, so ``timeout_s`` counts the case's own run time (not a fresh worker's start-up, which under
load took longer than short cases); the case is interrupted and the worker takes the next one. In
the driver, a hard limit of ``timeout_s +`` :data:`START_GRACE_S` from dispatch kills a worker that
does not answer (stuck inside compiled code, where the alarm cannot interrupt it).

:class:`ProcessPool` (the default backend) keeps ``jobs`` worker processes (``spawn`` start method:
fresh interpreters, no state forked from the driver) and hands each a case as soon as it is free; a
killed or dead worker is replaced by a fresh one. Workers ignore SIGINT (the driver handles Ctrl-C and
stops them) and, on Linux, are killed when the driver dies (``PR_SET_PDEATHSIG``), so a SIGKILL of
the sweep leaves no orphans computing. Each worker starts with one BLAS/OpenMP thread
(:data:`WORKER_THREAD_ENV`, unless the variable is set already): the pool is the parallelism, and
``jobs`` processes each running a threaded OpenBLAS would oversubscribe the cores (2 workers x 2
OpenBLAS threads on 2 cores). The Ray backend is :mod:`hlip.sweep.ray_backend`.

:class:`Inline` runs the items one after the other in the calling process (no start-up, no
pickling): for a single search that cannot run in parallel (``hlip cassie push``) and for tests.
"""

from __future__ import annotations

import contextlib
import ctypes
import multiprocessing
import multiprocessing.connection
import os
import signal
import sys
import threading
import time
from abc import ABC, abstractmethod
from collections import deque
from collections.abc import Callable, Generator, Sequence
from dataclasses import dataclass
from types import TracebackType
from typing import Any, Literal

from hlip.errors import InvalidParameter

__all__ = [
    "START_GRACE_S",
    "WORKER_THREAD_ENV",
    "CaseTimeout",
    "Executor",
    "Inline",
    "Outcome",
    "ProcessPool",
    "TaskFailure",
    "call_with_timeout",
    "default_jobs",
    "hard_limit_s",
]


def default_jobs() -> int:
    """The CPU cores this process may run on."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:  # pragma: no cover - not Linux
        return max(1, os.cpu_count() or 1)


@dataclass(frozen=True)
class TaskFailure:
    """Why an item has no result: ``"timeout"`` (killed at the limit) or ``"crash"`` (the worker
    died, or the function raised in a way the worker could not report)."""

    kind: Literal["timeout", "crash"]
    message: str


@dataclass(frozen=True)
class Outcome:
    """One finished item: its index in the input, the function's value or a failure, and the
    driver-side time from dispatch to result [s]."""

    index: int
    value: Any
    failure: TaskFailure | None
    latency_s: float


class Executor(ABC):
    """Runs ``fn(item)`` for every item, in parallel, yielding outcomes as they finish."""

    name: str = "executor"

    @abstractmethod
    def imap_unordered(
        self, fn: Callable[[Any], Any], items: Sequence[Any], timeout_s: float | None
    ) -> Generator[Outcome, None, None]:
        """Yield one :class:`Outcome` per item, in completion order."""

    @property
    @abstractmethod
    def workers(self) -> int:
        """How many items run at once."""

    def close(self) -> None:  # noqa: B027 - a backend without resources need not override it
        """Release the backend's resources (idempotent)."""

    def __enter__(self) -> Executor:
        return self

    def __exit__(
        self, exc_type: type[BaseException] | None, exc: BaseException | None, tb: TracebackType | None
    ) -> None:
        self.close()


class Inline(Executor):
    """Runs the items one after the other in this process, in input order (one worker). The
    per-case alarm of :func:`call_with_timeout` applies when called from the main thread; a crash
    in compiled code ends the caller too (no process boundary)."""

    name = "inline"

    @property
    def workers(self) -> int:
        return 1

    def imap_unordered(
        self, fn: Callable[[Any], Any], items: Sequence[Any], timeout_s: float | None
    ) -> Generator[Outcome, None, None]:
        for index, item in enumerate(items):
            t0 = time.monotonic()
            kind, value = call_with_timeout(fn, item, timeout_s)
            latency = time.monotonic() - t0
            if kind == "ok":
                yield Outcome(index, value, None, latency)
            else:
                failure = TaskFailure("timeout" if kind == "timeout" else "crash", str(value))
                yield Outcome(index, None, failure, latency)


_PR_SET_PDEATHSIG = 1
# One thread per BLAS / OpenMP runtime in each pool worker (set at spawn, before numpy loads).
WORKER_THREAD_ENV: dict[str, str] = {
    "OMP_NUM_THREADS": "1",
    "OPENBLAS_NUM_THREADS": "1",
    "MKL_NUM_THREADS": "1",
    "NUMEXPR_NUM_THREADS": "1",
}
_ENV_LOCK = threading.Lock()


@contextlib.contextmanager
def _worker_environment() -> Generator[None, None, None]:
    """:data:`WORKER_THREAD_ENV` in ``os.environ`` (the variables not set already) while a worker
    is spawned (it inherits the environment), restored afterwards."""
    with _ENV_LOCK:
        added = {k: v for k, v in WORKER_THREAD_ENV.items() if k not in os.environ}
        os.environ.update(added)
        try:
            yield
        finally:
            for key in added:
                os.environ.pop(key, None)


START_GRACE_S = 120.0  # allowance for a fresh worker's start-up (interpreter, imports) [s]


def _die_with_parent() -> None:
    if sys.platform.startswith("linux"):
        with contextlib.suppress(OSError):  # no glibc: the workers still end at EOF on their pipe
            ctypes.CDLL("libc.so.6", use_errno=True).prctl(_PR_SET_PDEATHSIG, signal.SIGKILL)


class CaseTimeout(BaseException):
    """Raised in a worker by the per-case alarm. A BaseException, so the ``except Exception`` of a
    runner (or of :func:`hlip.sweep.run.execute_case`) cannot swallow it."""


def call_with_timeout(fn: Callable[[Any], Any], item: Any, timeout_s: float | None) -> tuple[str, Any]:
    """``fn(item)`` in this process, stopped by an alarm (``SIGALRM``) after ``timeout_s``:
    ``("ok", value)``, ``("error", "Type: message")`` or ``("timeout", message)``. The alarm works in
    the main thread of a Unix process (pool workers, Ray's task executor); elsewhere only the
    driver's hard limit applies."""
    alarm = (
        timeout_s is not None
        and hasattr(signal, "setitimer")
        and threading.current_thread() is threading.main_thread()
    )
    previous: Any = None
    if alarm:

        def on_alarm(signum: int, frame: Any) -> None:
            raise CaseTimeout

        previous = signal.signal(signal.SIGALRM, on_alarm)
        signal.setitimer(signal.ITIMER_REAL, float(timeout_s or 0.0))
    try:
        return ("ok", fn(item))
    except CaseTimeout:
        return ("timeout", f"ran past the per-case timeout of {timeout_s:g} s")
    except Exception as exc:
        return ("error", f"{type(exc).__name__}: {exc}")
    finally:
        if alarm:
            signal.setitimer(signal.ITIMER_REAL, 0)
            signal.signal(signal.SIGALRM, previous)


def hard_limit_s(timeout_s: float | None) -> float | None:
    """The driver's limit from dispatch to result [s]: the per-case timeout plus
    :data:`START_GRACE_S` for a fresh worker's start-up; past it the worker is killed."""
    return None if timeout_s is None else timeout_s + START_GRACE_S


def _worker_main(conn: multiprocessing.connection.Connection) -> None:
    """A pool worker: receive ``(index, fn, item, timeout_s)``, reply ``(index, kind, value)``
    (:func:`call_with_timeout`)."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    _die_with_parent()
    while True:
        try:
            message = conn.recv()
        except (EOFError, OSError):
            return
        if message is None:
            return
        index, fn, item, timeout_s = message
        try:
            reply = (index, *call_with_timeout(fn, item, timeout_s))
        except CaseTimeout:  # the alarm fired between the case's end and its reset
            reply = (index, "timeout", f"ran past the per-case timeout of {timeout_s:g} s")
        try:
            conn.send(reply)
        except (BrokenPipeError, OSError):
            return


class _Worker:
    def __init__(self, ctx: Any) -> None:
        self.conn, child = ctx.Pipe()
        self.process = ctx.Process(target=_worker_main, args=(child,), daemon=True)
        with _worker_environment():
            self.process.start()
        child.close()

    def stop(self, grace_s: float = 5.0) -> None:
        with contextlib.suppress(OSError):  # already gone
            self.conn.send(None)
        self.process.join(grace_s)
        self.kill()

    def kill(self) -> None:
        if self.process.is_alive():
            self.process.kill()
        self.process.join()
        self.conn.close()


class ProcessPool(Executor):
    """``jobs`` local worker processes (default: the cores, :func:`default_jobs`)."""

    name = "pool"

    def __init__(self, jobs: int | None = None, *, start_method: str = "spawn") -> None:
        jobs = default_jobs() if jobs is None else jobs
        if isinstance(jobs, bool) or not isinstance(jobs, int) or jobs < 1:
            raise InvalidParameter("--jobs", jobs, "an integer >= 1")
        self._jobs = jobs
        self._ctx = multiprocessing.get_context(start_method)

    @property
    def workers(self) -> int:
        return self._jobs

    def imap_unordered(
        self, fn: Callable[[Any], Any], items: Sequence[Any], timeout_s: float | None
    ) -> Generator[Outcome, None, None]:
        pending = deque(enumerate(items))
        idle = [_Worker(self._ctx) for _ in range(min(self._jobs, len(pending)))]
        busy: dict[_Worker, tuple[int, float]] = {}
        limit = hard_limit_s(timeout_s)
        try:
            while pending or busy:
                while pending and idle:
                    worker = idle.pop()
                    index, item = pending.popleft()
                    worker.conn.send((index, fn, item, timeout_s))
                    busy[worker] = (index, time.monotonic())
                wait_s = None
                if limit is not None:
                    wait_s = max(0.0, min(t0 for _, t0 in busy.values()) + limit - time.monotonic())
                handles: list[Any] = [w.conn for w in busy] + [w.process.sentinel for w in busy]
                multiprocessing.connection.wait(handles, timeout=wait_s)
                for worker in list(busy):
                    index, t0 = busy[worker]
                    collected = self._collect(worker, index, t0, limit)
                    if collected is None:
                        continue
                    outcome, reusable = collected
                    del busy[worker]
                    if reusable:
                        idle.append(worker)
                    else:
                        worker.kill()
                        if pending:
                            idle.append(_Worker(self._ctx))
                    yield outcome
        finally:
            for worker in [*idle, *busy]:
                worker.stop(grace_s=0.0 if worker in busy else 5.0)

    @staticmethod
    def _collect(worker: _Worker, index: int, t0: float, limit: float | None) -> tuple[Outcome, bool] | None:
        """The outcome of ``worker``'s item if it has one now (a reply, a death or the hard limit),
        and whether the worker can take another item."""
        latency = time.monotonic() - t0
        if worker.conn.poll():
            try:
                _, kind, value = worker.conn.recv()
            except (EOFError, OSError):  # the pipe closed: the worker is exiting
                worker.process.join(5.0)
                code = worker.process.exitcode
                return Outcome(
                    index, None, TaskFailure("crash", f"worker died (exit code {code})"), latency
                ), False
            if kind == "ok":
                return Outcome(index, value, None, latency), True
            failure = TaskFailure("timeout" if kind == "timeout" else "crash", str(value))
            return Outcome(index, None, failure, latency), True
        if not worker.process.is_alive():
            code = worker.process.exitcode
            return Outcome(
                index, None, TaskFailure("crash", f"worker died (exit code {code})"), latency
            ), False
        if limit is not None and latency >= limit:
            message = f"no result {limit:g} s after dispatch (timeout + {START_GRACE_S:g} s start-up)"
            message += ": worker killed"
            return Outcome(index, None, TaskFailure("timeout", message), latency), False
        return None
