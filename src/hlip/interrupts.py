"""Ctrl-C and SIGTERM: the command line ends within seconds, in one line, and takes its workers along.

Contract of the ``hlip`` command (installed by :func:`install_cli_handlers` as the first thing
:func:`hlip.cli.main` does):

* the first SIGINT (Ctrl-C) or SIGTERM raises :class:`KeyboardInterrupt` in the main thread; ``main``
  prints ``hlip: interrupted`` and returns ``128 + signal`` (130 for SIGINT, 143 for SIGTERM);
* any later one ends the process at once (``os._exit``) with the same code;
* :func:`exit_now` then ends the ``hlip`` process without the interpreter's shutdown (whose
  ``atexit`` handlers join pool threads and child processes).

Process pools are made by :func:`worker_pool`, fed by :func:`submit_all` and waited on with
:func:`completed`:

* workers ignore SIGINT (a terminal's Ctrl-C reaches the whole process group; only the parent
  decides), get SIGKILL when the parent dies (Linux ``PR_SET_PDEATHSIG``) and exit on start if the
  parent is already gone;
* SIGINT and SIGTERM are blocked while ``submit`` starts workers, so a new worker never sees one
  during its start-up (the blocked mask is inherited, the worker unblocks after ignoring SIGINT);
* :func:`completed` waits in short slices, so the main thread handles a signal within 0.1 s;
* when the ``with`` block ends by an exception (the KeyboardInterrupt above included), queued jobs
  are cancelled and the workers are killed instead of waited for.
"""

from __future__ import annotations

import contextlib
import ctypes
import os
import signal
import sys
import threading
from collections.abc import Callable, Iterable, Iterator, Sequence
from concurrent.futures import FIRST_COMPLETED, Future, ProcessPoolExecutor, wait
from multiprocessing.context import BaseContext
from types import FrameType
from typing import Any, NoReturn

__all__ = [
    "check_interrupted",
    "completed",
    "exit_code",
    "exit_now",
    "install_cli_handlers",
    "interrupt_message",
    "restore_handlers",
    "submit_all",
    "was_interrupted",
    "worker_pool",
]

_SIGNALS = (signal.SIGINT, signal.SIGTERM)
_state: dict[str, int] = {"signum": 0, "announced": 0}


def exit_code() -> int:
    """128 + the number of the signal that interrupted the command (130 when none was recorded)."""
    return 128 + (_state["signum"] or int(signal.SIGINT))


def was_interrupted() -> bool:
    """Whether SIGINT / SIGTERM arrived since :func:`install_cli_handlers`."""
    return bool(_state["signum"])


def check_interrupted() -> None:
    """Raise ``KeyboardInterrupt`` when a signal was recorded (:func:`was_interrupted`) but its
    exception was lost on the way (swallowed by a library); called at the safe points of long
    commands."""
    if _state["signum"]:
        raise KeyboardInterrupt


def interrupt_message() -> str:
    """The one line printed on an interrupt (``hlip: interrupted`` or ``hlip: terminated``)."""
    _state["announced"] = 1
    return "hlip: terminated" if _state["signum"] == signal.SIGTERM else "hlip: interrupted"


def _again(signum: int, frame: FrameType | None) -> None:
    if not _state["announced"]:
        os.write(2, b"hlip: interrupted\n")
    os._exit(exit_code())


# Python functions that C calls back into while numba compiles (llvmlite's object cache): an
# exception raised in one cannot cross the C frames below it; CPython prints "Exception ignored
# on calling ctypes callback function" with a traceback and drops it
_C_CALLBACKS = frozenset({"_raw_object_cache_notify", "_raw_object_cache_getbuffer"})
_REDELIVER_S = 0.005


def _in_c_callback(frame: FrameType | None, depth: int = 8) -> bool:
    """Whether ``frame`` (or one of its ``depth`` callers) is one of llvmlite's C callbacks."""
    while frame is not None and depth > 0:
        code = frame.f_code
        if code.co_name in _C_CALLBACKS and "llvmlite" in code.co_filename:
            return True
        frame, depth = frame.f_back, depth - 1
    return False


def _first(signum: int, frame: FrameType | None) -> None:
    _state["signum"] = signum
    if _in_c_callback(frame):
        # (inside a C callback the KeyboardInterrupt would be printed as a traceback and lost: the
        # same signal again in a few milliseconds, when the callback has returned)
        main = threading.main_thread().ident
        if main is not None:
            t = threading.Timer(_REDELIVER_S, signal.pthread_kill, (main, signum))
            t.daemon = True
            t.start()
            return
    for s in _SIGNALS:
        signal.signal(s, _again)
    raise KeyboardInterrupt


Handlers = dict[int, Any]


def install_cli_handlers() -> Handlers:
    """Install the command's SIGINT / SIGTERM handlers (main thread only; no-op elsewhere) and
    return the previous ones (for :func:`restore_handlers`)."""
    if threading.current_thread() is not threading.main_thread():
        return {}
    _state["signum"] = 0
    _state["announced"] = 0
    return {int(s): signal.signal(s, _first) for s in _SIGNALS}


def restore_handlers(previous: Handlers) -> None:
    """Put back the handlers :func:`install_cli_handlers` replaced."""
    for s, h in previous.items():
        if h is not None:
            signal.signal(s, h)


def exit_now(code: int) -> NoReturn:
    """Flush stdout / stderr and end the process with ``code`` without the interpreter's shutdown
    (which joins pool threads and child processes, and during which Python restores the default
    SIGINT action)."""
    for stream in (sys.stdout, sys.stderr):
        with contextlib.suppress(Exception):
            stream.flush()
    os._exit(code)


def _set_parent_death_signal() -> None:
    if not sys.platform.startswith("linux"):
        return
    with contextlib.suppress(OSError, AttributeError):
        libc = ctypes.CDLL(None, use_errno=True)
        libc.prctl(1, int(signal.SIGKILL), 0, 0, 0)  # PR_SET_PDEATHSIG = 1


def _init_worker(parent_pid: int, user_init: Callable[..., Any] | None, user_args: tuple[Any, ...]) -> None:
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.signal(signal.SIGTERM, signal.SIG_DFL)
    _set_parent_death_signal()
    signal.pthread_sigmask(signal.SIG_UNBLOCK, _SIGNALS)
    if os.getppid() != parent_pid:  # the parent died while this worker started
        os._exit(1)
    if user_init is not None:
        user_init(*user_args)


def _kill_workers(pool: ProcessPoolExecutor) -> None:
    procs = list((getattr(pool, "_processes", None) or {}).values())
    manager = getattr(pool, "_executor_manager_thread", None)  # shutdown() forgets it
    pool.shutdown(wait=False, cancel_futures=True)
    for p in procs:
        with contextlib.suppress(Exception):
            p.kill()
    for p in procs:
        with contextlib.suppress(Exception):
            p.join(timeout=1.0)
    # The pool's manager thread notices the dead workers and fails their futures with
    # BrokenProcessPool; wait for it, so that no future is left pending when the block exits.
    if manager is not None:
        with contextlib.suppress(Exception):
            manager.join(timeout=5.0)


@contextlib.contextmanager
def worker_pool(
    max_workers: int,
    *,
    mp_context: BaseContext | None = None,
    initializer: Callable[..., Any] | None = None,
    initargs: tuple[Any, ...] = (),
) -> Iterator[ProcessPoolExecutor]:
    """A :class:`~concurrent.futures.ProcessPoolExecutor` whose workers are killed, not waited for,
    when the block ends by an exception (module docstring). Submit with :func:`submit_all`."""
    pool = ProcessPoolExecutor(
        max_workers=max(1, int(max_workers)),
        mp_context=mp_context,
        initializer=_init_worker,
        initargs=(os.getpid(), initializer, tuple(initargs)),
    )
    try:
        yield pool
    except BaseException:
        _kill_workers(pool)
        raise
    pool.shutdown(wait=True)


def submit_all(
    pool: ProcessPoolExecutor, fn: Callable[..., Any], arguments: Iterable[Sequence[Any]]
) -> list[Future[Any]]:
    """``pool.submit(fn, *args)`` for each ``args``, with SIGINT / SIGTERM blocked meanwhile (workers
    start inside ``submit``); a signal that arrives meanwhile is delivered right after."""
    old = signal.pthread_sigmask(signal.SIG_BLOCK, _SIGNALS)
    try:
        return [pool.submit(fn, *args) for args in arguments]
    finally:
        signal.pthread_sigmask(signal.SIG_SETMASK, old)


_POLL_S = 0.1  # [s] slice of a wait on the pool


def completed(futures: Iterable[Future[Any]], *, ordered: bool = True) -> Iterator[Future[Any]]:
    """Yield ``futures`` once done, in submission order (``ordered``) or as they complete.

    The wait is cut into 0.1 s slices: a signal delivered to another thread of the process (numpy's
    BLAS threads, the pool's own) does not wake a blocked lock in the main thread, so a plain
    ``result()`` would handle Ctrl-C only when the next job finishes.

    Each slice also checks :func:`was_interrupted`: a ``KeyboardInterrupt`` raised inside a C
    extension's import can reach a library's ``except ImportError`` fallback and be swallowed (a
    SIGINT 0.24 s into ``hlip aslip sweep`` was, and the sweep ran on for 5.8 s); the recorded signal
    still ends the command at the next slice."""
    pending = list(futures)
    if ordered:
        for f in pending:
            while True:
                check_interrupted()
                try:
                    f.exception(timeout=_POLL_S)
                    break
                except TimeoutError:
                    continue
            yield f
        return
    while pending:
        check_interrupted()
        done, _ = wait(pending, timeout=_POLL_S, return_when=FIRST_COMPLETED)
        for f in done:
            pending.remove(f)
            yield f
