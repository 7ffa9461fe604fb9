"""Ctrl-C at any moment of a pooled command: one line, exit 130 within 5 s, workers gone; a second
Ctrl-C ends at once; the pool helpers kill their workers on an exception."""

from __future__ import annotations

import os
import re
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from hlip.interrupts import submit_all, worker_pool

EXIT_WITHIN_S = 5.0
_HLIP = Path(sys.executable).with_name("hlip")
_CMD = [str(_HLIP)] if _HLIP.is_file() else [sys.executable, "-m", "hlip.cli"]
# 161 walks: about 10 s of pool work on 2 cores, so every moment up to 4 s falls inside the run (the
# compiled aSLIP simulator walks 10 s in about 0.1 s, and nine walks ended before 2.8 s).
SWEEP = ["aslip", "sweep", "--velocities", "0.1:0.9:0.005"]


def _children(pid: int) -> set[int]:
    kids: set[int] = set()
    try:
        for task in os.listdir(f"/proc/{pid}/task"):
            text = Path(f"/proc/{pid}/task/{task}/children").read_text()
            kids.update(int(k) for k in text.split())
    except OSError:
        pass
    return kids


def _alive(pid: int) -> bool:
    try:
        state = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0]
    except OSError:
        return False
    return state != "Z"


def _interrupt_at(delay_s: float, signals: int = 1) -> tuple[int, str, float, set[int]]:
    proc = subprocess.Popen([*_CMD, *SWEEP], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    time.sleep(delay_s)
    kids = _children(proc.pid)
    t0 = time.monotonic()
    for _ in range(signals):
        proc.send_signal(signal.SIGINT)
        time.sleep(0.05)
    try:
        _, err = proc.communicate(timeout=EXIT_WITHIN_S + 5)
    except subprocess.TimeoutExpired:
        proc.kill()
        _, err = proc.communicate()
        return -999, err, time.monotonic() - t0, kids
    return proc.returncode, err, time.monotonic() - t0, kids


def _before_hlip(code: int, err: str) -> bool:
    """Whether the signal came while the interpreter was still starting, before hlip's first line
    (:mod:`hlip._entry`): killed by the default action (exit -2), or a traceback without a frame
    of the hlip package (``site`` and the ``.pth`` hooks of installed packages)."""
    if code == -signal.SIGINT:
        return True
    return "Traceback" in err and not re.search(r'File "[^"]*[/\\]hlip[/\\][^"]*\.py"', err)


@pytest.mark.slow
@pytest.mark.skipif(not Path("/proc/self/task").is_dir(), reason="reads /proc (Linux)")
def test_sigint_at_ten_random_moments_of_a_pooled_sweep() -> None:
    """Moments from 0.05 s (start-up: the imports of numpy, casadi, the aSLIP model) to 4 s (walks
    running in the pool). Each ends within 5 s with exit 130, the one line, no traceback, and no
    live worker. A moment that falls before hlip's first line (Python's own start-up, see
    :func:`_before_hlip`) is counted apart and redrawn; at most 5 of those are allowed."""
    rng = np.random.default_rng(20261216)  # seeded: a failure names its moment and repeats
    done, early = 0, []
    while done < 10:
        delay = float(rng.uniform(0.05, 4.0))
        code, err, took, kids = _interrupt_at(delay)
        where = f"SIGINT at {delay:.3f} s: exit {code} after {took:.2f} s, stderr {err[-600:]!r}"
        if _before_hlip(code, err):
            early.append(where)
            assert len(early) <= 5, early
            continue
        assert "Traceback" not in err, where
        assert code == 130, where
        assert took < EXIT_WITHIN_S, where
        assert err.rstrip().splitlines()[-1] == "hlip: interrupted", where
        deadline = time.monotonic() + 2.0
        while any(_alive(k) for k in kids) and time.monotonic() < deadline:
            time.sleep(0.05)
        assert not any(_alive(k) for k in kids), f"workers {kids} still alive; {where}"
        done += 1


@pytest.mark.slow
def test_second_sigint_ends_at_once() -> None:
    code, err, took, _ = _interrupt_at(2.0, signals=3)
    assert "Traceback" not in err, err
    assert code == 130 and took < EXIT_WITHIN_S, (code, took, err)
    assert err.count("hlip: interrupted") == 1, err


def _sleep(seconds: float) -> int:
    time.sleep(seconds)
    return os.getpid()


def test_worker_pool_kills_its_workers_on_an_exception() -> None:
    t0 = time.monotonic()
    pids: list[int] = []
    with pytest.raises(KeyboardInterrupt), worker_pool(2) as pool:
        futures = submit_all(pool, _sleep, [(0.0,), (60.0,), (60.0,)])
        pids = [futures[0].result(timeout=30)]
        pids += [p.pid for p in pool._processes.values()]  # type: ignore[union-attr]
        raise KeyboardInterrupt
    assert time.monotonic() - t0 < 20.0  # not the 60 s of the running jobs
    assert all(f.cancelled() or f.done() for f in futures)
    time.sleep(0.2)
    assert not any(_alive(p) for p in pids), pids


def test_worker_pool_returns_results_in_order() -> None:
    with worker_pool(2) as pool:
        futures = submit_all(pool, pow, [(2, k) for k in range(6)])
        assert [f.result() for f in futures] == [1, 2, 4, 8, 16, 32]


def test_sigint_inside_an_llvmlite_callback_is_delivered_after_it() -> None:
    """A Ctrl-C whose handler runs inside one of llvmlite's C callbacks (numba compiling, on a
    first run) does not raise there (CPython would print the KeyboardInterrupt as an "Exception
    ignored ... Traceback" and drop it: what a random-moment SIGINT of the sweep above once
    printed): the handler records it and the same signal comes again a few milliseconds later,
    raising KeyboardInterrupt in ordinary Python code."""
    from hlip import interrupts

    class Code:
        co_name = "_raw_object_cache_notify"
        co_filename = "/site-packages/llvmlite/binding/executionengine.py"

    class Frame:
        f_code = Code()
        f_back = None

    previous = interrupts.install_cli_handlers()
    try:
        interrupts._first(signal.SIGINT, Frame())  # type: ignore[arg-type]  # returns: no raise
        assert interrupts.was_interrupted()
        t0 = time.monotonic()
        with pytest.raises(KeyboardInterrupt):
            while time.monotonic() - t0 < 2.0:
                time.sleep(0.001)
        assert time.monotonic() - t0 < 0.5
    finally:
        interrupts.restore_handlers(previous)
