"""The Ray backend of a sweep (``pip install 'hlip[ray]'``): the same cases on a Ray cluster.

``RayExecutor("auto")`` starts a private local Ray instance (``ray.init(address="local")``, with
``jobs`` CPUs, default the cores; it never joins a cluster someone else started on this machine).
Its workers run at niceness 0, like the pool's: Ray's default (15) starved them on a shared machine
(measured: about 4.5 % of a core per worker at load 19, a 10 s walk took 290 s instead of ~55 s);
``RayExecutor(ADDRESS)`` joins an existing cluster (``HOST:6379`` of a head started with
``ray start --head``, or ``ray://HOST:10001`` through Ray Client). Every case is one Ray task with
one CPU and no retries (a case is recorded once, failed or not). At most as many tasks as the
cluster has CPUs are in flight. The timeout works as in the pool: an alarm in the task
(:func:`~hlip.sweep.executor.call_with_timeout`) from the case's start, and a hard limit of
``timeout_s +`` :data:`~hlip.sweep.executor.START_GRACE_S` from submission, past which the task is
cancelled with ``ray.cancel(force=True)`` (its worker process is killed).
Every node needs hlip installed (same version) and the Cassie model (``MENAGERIE_ROOT``); see
docs/sweeps.md.
"""

from __future__ import annotations

import logging
import time
from collections import deque
from collections.abc import Callable, Generator, Sequence
from typing import Any

from hlip.errors import InvalidParameter
from hlip.sweep.executor import (
    START_GRACE_S,
    Executor,
    Outcome,
    TaskFailure,
    call_with_timeout,
    default_jobs,
    hard_limit_s,
)

__all__ = ["RayExecutor", "ray_available"]

_OBJECT_STORE_BYTES = 200 * 1024**2  # a local instance's object store: rows are small
_POLL_S = 1.0  # longest single ray.wait [s]


def ray_available() -> bool:
    """Whether ``import ray`` works."""
    try:
        import ray  # noqa: F401
    except ImportError:
        return False
    return True


def _call_limited(fn: Callable[[Any], Any], item: Any, timeout_s: float | None) -> tuple[str, Any]:
    return call_with_timeout(fn, item, timeout_s)


class RayExecutor(Executor):
    """Cases as Ray tasks on a local instance (``address="auto"``) or a cluster (its address)."""

    name = "ray"

    def __init__(self, address: str = "auto", *, jobs: int | None = None) -> None:
        try:
            import ray
        except ImportError:
            raise InvalidParameter(
                "--ray", address, "usable after installing Ray: pip install 'hlip[ray]'"
            ) from None
        if jobs is not None and (isinstance(jobs, bool) or not isinstance(jobs, int) or jobs < 1):
            raise InvalidParameter("--jobs", jobs, "an integer >= 1")
        self._ray = ray
        self._owns = False
        if not ray.is_initialized():
            options: dict[str, Any] = {
                "include_dashboard": False,
                "log_to_driver": False,
                "logging_level": logging.WARNING,
            }
            t0 = time.monotonic()
            if address == "auto":
                ray.init(
                    address="local",
                    num_cpus=jobs or default_jobs(),
                    object_store_memory=_OBJECT_STORE_BYTES,
                    _system_config={"worker_niceness": 0},
                    **options,
                )
            else:
                try:
                    ray.init(address=address, **options)
                except (ConnectionError, ValueError) as exc:
                    raise InvalidParameter(
                        "--ray", address, f"'auto' or the address of a running Ray cluster ({exc})"
                    ) from None
            self.startup_s = time.monotonic() - t0
            self._owns = True
        else:
            self.startup_s = 0.0
        cpus = int(ray.cluster_resources().get("CPU", 1))
        self._capacity = max(1, min(cpus, jobs) if jobs is not None else cpus)
        self._remote = ray.remote(num_cpus=1, max_retries=0)(_call_limited)

    @property
    def workers(self) -> int:
        return self._capacity

    def imap_unordered(
        self, fn: Callable[[Any], Any], items: Sequence[Any], timeout_s: float | None
    ) -> Generator[Outcome, None, None]:
        ray = self._ray
        pending = deque(enumerate(items))
        running: dict[Any, tuple[int, float]] = {}
        limit = hard_limit_s(timeout_s)
        try:
            while pending or running:
                while pending and len(running) < self._capacity:
                    index, item = pending.popleft()
                    running[self._remote.remote(fn, item, timeout_s)] = (index, time.monotonic())
                wait_s = _POLL_S  # short waits: Ctrl-C (KeyboardInterrupt) is seen between them
                if limit is not None:
                    next_limit = min(t0 for _, t0 in running.values()) + limit - time.monotonic()
                    wait_s = max(0.0, min(wait_s, next_limit))
                ready, _ = ray.wait(list(running), num_returns=1, timeout=wait_s)
                for ref in ready:
                    index, t0 = running.pop(ref)
                    latency = time.monotonic() - t0
                    try:
                        kind, value = ray.get(ref)
                    except Exception as exc:  # RayTaskError, WorkerCrashedError, ...
                        message = f"{type(exc).__name__}: {str(exc).splitlines()[0] if str(exc) else ''}"
                        yield Outcome(index, None, TaskFailure("crash", message), latency)
                        continue
                    if kind == "ok":
                        yield Outcome(index, value, None, latency)
                    else:
                        failure = TaskFailure("timeout" if kind == "timeout" else "crash", str(value))
                        yield Outcome(index, None, failure, latency)
                if limit is not None:
                    now = time.monotonic()
                    for ref, (index, t0) in list(running.items()):
                        if now - t0 >= limit:
                            ray.cancel(ref, force=True)
                            del running[ref]
                            message = (
                                f"no result {limit:g} s after submission (timeout + {START_GRACE_S:g} s "
                                "start-up): task cancelled"
                            )
                            yield Outcome(index, None, TaskFailure("timeout", message), now - t0)
        finally:
            for ref in running:
                ray.cancel(ref, force=True)

    def close(self) -> None:
        if self._owns and self._ray.is_initialized():
            self._ray.shutdown()
        self._owns = False
