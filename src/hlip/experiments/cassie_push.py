"""Push robustness of the Cassie walking controller: the largest pelvis push each composition survives.

While the robot walks (command at ``command_time``, converged by ``push_time_s``), one force pulse of
``PUSH_DURATION_S`` = 0.1 s is applied to the pelvis body. The pulse is an **external disturbance**:
:func:`hlip.sim.walk.run_walk` writes it into MuJoCo's ``xfrc_applied`` of the pelvis body (world
frame, at the body's COM) for the ticks with ``t_s <= t < t_s + duration_s``; the controller is not
told about it and nothing else assists the robot. Directions: ``"forward"`` = +x (world, the walking
direction), ``"lateral"`` = +y (to the robot's left), ``"backward"`` = -x, ``"right"`` = -y.

A trial survives when the run reaches its end, ``OBSERVE_S`` = 3 s after the pulse, without a fall
(pelvis above :data:`hlip.sim.walk.FALL_HEIGHT_M`, see

:func:`hlip.experiments.cassie_runs.walk_ended_early`). The largest surviving magnitude is searched
on a ladder of ``step_n`` (25 N) steps up to ``max_n``, either by bisection on the ladder (assumes
that survival is monotone in the magnitude; 1 + log2(max_n / step_n) trials) or by climbing the
ladder until the first fall. Every trial is reported, so a non-monotone case is visible.

The push time is a fixed simulated time, so the gait phase at the push differs between compositions;
the domain and stance at the push are recorded with each trial.

Every trial is one case of the sweep runner: a :class:`PushCase` run by :data:`TRIAL_RUNNER` (a
:class:`hlip.sweep.runner.CaseRunner`) through :func:`hlip.sweep.run.execute_case` on an
:class:`hlip.sweep.executor.Executor`. :func:`run_push_searches` advances all searches in rounds:
each round submits the next trial of every unfinished search at once (the searches are
independent; within one the next magnitude depends on the last result), so a table of 8 searches
keeps a pool busy. :func:`run_push_table` uses a :class:`~hlip.sweep.executor.ProcessPool`;
:func:`max_survivable_push` (one search: nothing to run in parallel) runs in the calling process
(:class:`~hlip.sweep.executor.Inline`). A trial that raises or dies ends the search with an error
naming it (a push study has no "error" verdict).

Figure/table ``cassie_push`` (in :data:`hlip.experiments.FIGURE_MODULES`):
``cassie_push.json`` (all trials, the settings) and ``cassie_push.png`` (bars per composition and
direction).
"""

from __future__ import annotations

import json
import math
import sys
from collections.abc import Callable, Generator, Mapping, Sequence
from dataclasses import asdict, dataclass, field, fields, replace
from pathlib import Path
from typing import Any, Literal

import numpy as np

from hlip import __version__
from hlip.config import to_dict
from hlip.domain import Domain
from hlip.errors import InvalidParameter
from hlip.experiments.cassie_runs import walk_ended_early
from hlip.orbits import Stance
from hlip.sim.walk import Push, WalkConfig, WalkLog, run_walk
from hlip.sweep.executor import Executor, Inline, ProcessPool
from hlip.sweep.run import execute_case

__all__ = [
    "COMPOSITIONS",
    "DIRECTIONS",
    "FIGURES",
    "MAX_PULSE_S",
    "OBSERVE_S",
    "PUSH_DURATION_S",
    "TRIAL_RUNNER",
    "PushCase",
    "PushResult",
    "PushSettings",
    "PushTrial",
    "PushTrialRunner",
    "make_cassie_push",
    "max_survivable_push",
    "push_base_config",
    "push_config",
    "push_trial",
    "push_vector_n",
    "result_json",
    "run_push_searches",
    "run_push_table",
]

Direction = Literal["forward", "lateral", "backward", "right"]
DIRECTIONS: dict[str, tuple[float, float, float]] = {
    "forward": (1.0, 0.0, 0.0),
    "lateral": (0.0, 1.0, 0.0),
    "backward": (-1.0, 0.0, 0.0),
    "right": (0.0, -1.0, 0.0),
}
PUSH_DURATION_S = 0.1
MAX_PULSE_S = 10.0  # [s] longest pulse of ``hlip cassie push`` (a push, not a constant force)
OBSERVE_S = 3.0
COMPOSITIONS: tuple[tuple[str, str], ...] = (("p1", "p2"), ("p2", "p1"), ("p1", "p1"), ("p2", "p2"))


@dataclass(frozen=True)
class PushSettings:
    """The walk a push is applied to and the search ladder (SI units).

    Attributes:
        velocity: Commanded (vx, vy) [m/s] from ``command_time_s``.
        command_time_s: When the command starts [s].
        push_time_s: Start of the pulse [s].
        pulse_s: Pulse duration [s].
        observe_s: Time after the pulse that the robot must stay up [s].
        step_n: Ladder step [N].
        max_n: Largest magnitude tried [N].
        strategy: ``"bisection"`` or ``"ladder"``.
    """

    velocity: tuple[float, float] = (0.2, 0.0)
    command_time_s: float = 2.0
    push_time_s: float = 5.0
    pulse_s: float = PUSH_DURATION_S
    observe_s: float = OBSERVE_S
    step_n: float = 25.0
    max_n: float = 400.0
    strategy: Literal["bisection", "ladder"] = "bisection"

    def __post_init__(self) -> None:
        for name in ("push_time_s", "pulse_s", "observe_s", "step_n", "max_n"):
            v = float(getattr(self, name))
            if not (math.isfinite(v) and v > 0):
                raise InvalidParameter(name, getattr(self, name), "a finite number > 0")
        if self.max_n < self.step_n:
            raise InvalidParameter("max_n", self.max_n, f">= step_n = {self.step_n}")
        if self.max_n / self.step_n > 1000:
            raise InvalidParameter("max_n / step_n", self.max_n / self.step_n, "<= 1000 ladder rungs")
        if self.strategy not in ("bisection", "ladder"):
            raise InvalidParameter("strategy", self.strategy, "'bisection' or 'ladder'")
        if self.command_time_s > self.push_time_s:
            raise InvalidParameter(
                "command_time_s", self.command_time_s, f"<= push_time_s = {self.push_time_s}"
            )

    @property
    def duration_s(self) -> float:
        """Simulated time of one trial [s]: until ``observe_s`` after the end of the pulse."""
        return self.push_time_s + self.pulse_s + self.observe_s


def push_vector_n(direction: str, magnitude_n: float) -> tuple[float, float, float]:
    """World-frame force [N] of ``magnitude_n`` in ``direction`` (see :data:`DIRECTIONS`)."""
    if direction not in DIRECTIONS:
        raise InvalidParameter("direction", direction, " or ".join(repr(d) for d in DIRECTIONS))
    m = float(magnitude_n)
    if not (math.isfinite(m) and m >= 0):
        raise InvalidParameter("magnitude_n", magnitude_n, "a finite number >= 0")
    ux, uy, uz = DIRECTIONS[direction]
    return (m * ux, m * uy, m * uz)


def push_config(
    base: WalkConfig, direction: str, magnitude_n: float, *, t_s: float, duration_s: float = PUSH_DURATION_S
) -> WalkConfig:
    """``base`` with one more pulse on the pelvis: ``magnitude_n`` [N] in ``direction`` from ``t_s``
    for ``duration_s`` [s] (impulse ``magnitude_n * duration_s`` [N s])."""
    if not (math.isfinite(t_s) and t_s >= 0):
        raise InvalidParameter("t_s", t_s, "a finite number >= 0")
    if not (math.isfinite(duration_s) and duration_s > 0):
        raise InvalidParameter("duration_s", duration_s, "a finite number > 0")
    push = Push(t_s=float(t_s), duration_s=float(duration_s), force_n=push_vector_n(direction, magnitude_n))
    return replace(base, pushes=(*base.pushes, push))


@dataclass(frozen=True)
class PushTrial:
    """One run with one pulse."""

    magnitude_n: float
    survived: bool
    end_time_s: float
    min_pelvis_height_m: float
    domain_at_push: str  # "stand", "dsp" or "ssp"
    stance_at_push: str  # "left", "right" (SSP) or "none"
    wall_s: float


@dataclass(frozen=True)
class PushResult:
    """The search for one composition and direction."""

    composition: str
    direction: str
    max_survived_n: float  # largest magnitude that survived (0: none of the tried ones)
    censored: bool  # True when max_n itself survived (the limit is at least max_survived_n)
    trials: tuple[PushTrial, ...] = field(default_factory=tuple)
    pulse_s: float = PUSH_DURATION_S

    @property
    def max_impulse_ns(self) -> float:
        """``max_survived_n`` times the pulse duration [N s]."""
        return self.max_survived_n * self.pulse_s


def push_base_config(
    sagittal: str, coronal: str, s: PushSettings, tree: WalkConfig | None = None
) -> WalkConfig:
    """The walk of a push trial: ``tree`` (default: the default config tree) with the composition,
    the command and the duration of ``s``."""
    return replace(
        tree if tree is not None else WalkConfig(),
        sagittal=sagittal,  # type: ignore[arg-type]
        coronal=coronal,  # type: ignore[arg-type]
        velocity=s.velocity,
        duration=s.duration_s,
        command_time=s.command_time_s,
    )


def _stance_label(code: int) -> str:
    return Stance(code).name.lower() if code >= 0 else "none"


def push_trial(base: WalkConfig, direction: str, magnitude_n: float, settings: PushSettings) -> PushTrial:
    """Run ``base`` with one pulse (``settings.push_time_s``, ``settings.pulse_s``) and judge it."""
    cfg = replace(
        push_config(base, direction, magnitude_n, t_s=settings.push_time_s, duration_s=settings.pulse_s),
        duration=settings.duration_s,
    )
    log: WalkLog = run_walk(cfg)
    i = int(np.clip(np.searchsorted(log.t, settings.push_time_s), 0, max(log.t.size - 1, 0)))
    return PushTrial(
        magnitude_n=float(magnitude_n),
        survived=not walk_ended_early(log),
        end_time_s=float(log.t[-1]) if log.t.size else 0.0,
        min_pelvis_height_m=float(log.pelvis_height.min()) if log.t.size else 0.0,
        domain_at_push=Domain(int(log.domain[i])).label if log.t.size else "none",
        stance_at_push=_stance_label(int(log.stance[i])) if log.t.size else "none",
        wall_s=float(log.wall_s),
    )


@dataclass(frozen=True)
class PushCase:
    """One trial as a sweep case: the walk ``base``, the push ``direction`` and ``magnitude_n`` [N],
    and the settings (push time, pulse, observation)."""

    base: WalkConfig = field(default_factory=WalkConfig)
    direction: str = "lateral"
    magnitude_n: float = 0.0
    settings: PushSettings = field(default_factory=PushSettings)


_TRIAL_KEYS = tuple(f.name for f in fields(PushTrial))


@dataclass(frozen=True)
class PushTrialRunner:
    """The :class:`hlip.sweep.runner.CaseRunner` of a push trial: :func:`push_trial` of a
    :class:`PushCase`; its summary is the :class:`PushTrial` as a dict, status ``"pass"`` when the
    robot survived, ``"fall"`` otherwise."""

    @property
    def config_type(self) -> type:
        return PushCase

    @property
    def summary_keys(self) -> tuple[str, ...]:
        return _TRIAL_KEYS

    @property
    def default_keep(self) -> tuple[str, ...]:
        return _TRIAL_KEYS

    def default_config(self) -> PushCase:
        return PushCase()

    def __call__(self, case: PushCase) -> dict[str, Any]:
        return asdict(push_trial(case.base, case.direction, case.magnitude_n, case.settings))

    def status(self, summary: Mapping[str, Any]) -> str:
        return "pass" if summary["survived"] else "fall"


TRIAL_RUNNER = PushTrialRunner()


def _search(n_rungs: int, strategy: str) -> Generator[int, bool, int]:
    """The ladder search as a coroutine: yields the next rung k to try (magnitude k * step_n), is
    sent whether it survived, returns the largest surviving rung (0: none)."""
    if strategy == "ladder":
        best = 0
        for k in range(1, n_rungs + 1):
            if not (yield k):
                break
            best = k
        return best
    if (yield n_rungs):
        return n_rungs
    lo, hi = 0, n_rungs  # invariant: lo survives (0: no push, assumed), hi falls
    while hi - lo > 1:
        mid = (lo + hi) // 2
        if (yield mid):
            lo = mid
        else:
            hi = mid
    return lo


@dataclass
class _Search:
    """The state of one search (mutable: the driver's bookkeeping, never shared)."""

    base: WalkConfig
    direction: str
    coroutine: Generator[int, bool, int]
    rung: int | None
    trials: dict[int, PushTrial] = field(default_factory=dict)
    best: int = 0


def run_push_searches(
    searches: Sequence[tuple[str, str, str]],
    settings: PushSettings | None = None,
    executor: Executor | None = None,
    *,
    progress: Callable[[str], None] | None = None,
    tree: WalkConfig | None = None,
) -> list[PushResult]:
    """:func:`max_survivable_push` for every ``(sagittal, coronal, direction)`` of ``searches``,
    their trials run as sweep cases on ``executor`` (default: :class:`~hlip.sweep.executor.Inline`),
    one round of next trials at a time (see the module docstring). Results in input order."""
    s = settings if settings is not None else PushSettings()
    ex = executor if executor is not None else Inline()
    n_rungs = math.floor(s.max_n / s.step_n + 1e-9)
    state: list[_Search] = []
    for sagittal, coronal, direction in searches:
        push_vector_n(direction, 0.0)  # validates the direction
        coroutine = _search(n_rungs, s.strategy)
        base = push_base_config(sagittal, coronal, s, tree)
        state.append(_Search(base, direction, coroutine, next(coroutine)))
    while active := [st for st in state if st.rung is not None]:
        payloads = [
            (TRIAL_RUNNER, PushCase(st.base, st.direction, (st.rung or 0) * s.step_n, s)) for st in active
        ]
        for outcome in ex.imap_unordered(execute_case, payloads, None):
            st = active[outcome.index]
            case = payloads[outcome.index][1]
            value: dict[str, Any] = outcome.value if outcome.failure is None else {}
            if outcome.failure is not None or value["error"] is not None:
                why = outcome.failure.message if outcome.failure is not None else value["error"]
                raise RuntimeError(
                    f"push trial {st.base.name} {st.direction} {case.magnitude_n:g} N failed: {why}"
                )
            trial = PushTrial(**value["summary"])
            st.trials[st.rung or 0] = trial
            if progress is not None:
                progress(
                    f"{st.base.name} {st.direction} {trial.magnitude_n:g} N: "
                    + ("survived" if trial.survived else f"fell at {trial.end_time_s:.2f} s")
                )
            try:
                st.rung = st.coroutine.send(trial.survived)
            except StopIteration as stop:
                st.rung, st.best = None, int(stop.value)
    return [
        PushResult(
            composition=st.base.name,
            direction=st.direction,
            max_survived_n=st.best * s.step_n,
            censored=st.best == n_rungs,
            trials=tuple(st.trials[k] for k in sorted(st.trials)),
            pulse_s=s.pulse_s,
        )
        for st in state
    ]


def max_survivable_push(
    sagittal: str,
    coronal: str,
    direction: str,
    settings: PushSettings | None = None,
    *,
    progress: Callable[[str], None] | None = None,
    tree: WalkConfig | None = None,
    executor: Executor | None = None,
) -> PushResult:
    """The largest ladder magnitude (multiples of ``step_n`` up to ``max_n`` [N]) that the composition
    survives in ``direction`` (see the module docstring for the search and the criterion); ``tree``:
    the config tree of the walks (default: the defaults); ``executor``: where the trials run
    (default: in this process, one after the other)."""
    (result,) = run_push_searches(
        [(sagittal, coronal, direction)], settings, executor, progress=progress, tree=tree
    )
    return result


def result_json(r: PushResult) -> dict[str, Any]:
    return {
        "composition": r.composition,
        "direction": r.direction,
        "max_survived_n": r.max_survived_n,
        "max_impulse_ns": r.max_impulse_ns,
        "censored": r.censored,
        "trials": [asdict(t) for t in r.trials],
    }


def _stderr(msg: str) -> None:
    sys.stderr.write(f"cassie push: {msg}\n")
    sys.stderr.flush()


def run_push_table(
    compositions: Sequence[tuple[str, str]],
    directions: Sequence[str],
    settings: PushSettings,
    *,
    workers: int = 2,
    executor: Executor | None = None,
) -> list[dict[str, Any]]:
    """:func:`max_survivable_push` for every (composition, direction) (:func:`result_json` each, in
    that order), the trials on ``executor`` (default: a process pool of ``workers`` processes, at
    most one per search); progress lines on stderr."""
    jobs = [(sg, cr, d) for sg, cr in compositions for d in directions]
    if executor is not None:
        results = run_push_searches(jobs, settings, executor, progress=_stderr)
    else:
        with ProcessPool(max(1, min(workers, len(jobs)))) as pool:
            results = run_push_searches(jobs, settings, pool, progress=_stderr)
    return [result_json(r) for r in results]


def make_cassie_push(out_dir: Path, *, quick: bool = False) -> list[Path]:
    """Push-robustness table: ``cassie_push.json`` (settings, every trial) and ``cassie_push.png``.

    Full: the four compositions walking at (0.2, 0) m/s, forward and lateral pushes at 5 s, ladder
    25 N up to 400 N by bisection. Quick (tests): sP1-cP2, lateral, 1 s after the push, ladder of
    200 N up to 400 N (two trials).
    """
    if quick:
        settings = PushSettings(command_time_s=1.5, push_time_s=2.0, observe_s=1.0, step_n=200.0, max_n=400.0)
        comps: Sequence[tuple[str, str]] = COMPOSITIONS[:1]
        directions: Sequence[str] = ("lateral",)
    else:
        settings = PushSettings()
        comps = COMPOSITIONS
        directions = ("forward", "lateral")
    results = run_push_table(comps, directions, settings)
    out_dir.mkdir(parents=True, exist_ok=True)
    js = out_dir / "cassie_push.json"
    js.write_text(
        json.dumps(
            {
                "settings": {**asdict(settings), "duration_s": settings.duration_s},
                "base_config": to_dict(push_base_config(*comps[0], settings)),
                "version": __version__,
                "directions": {d: DIRECTIONS[d] for d in directions},
                "criterion": (
                    f"no fall (pelvis > 0.55 m, run not ended) for {settings.observe_s:g} s after the pulse"
                ),
                "force": "external: MuJoCo xfrc_applied on the pelvis body (world frame, at its COM)",
                "results": results,
            },
            indent=2,
        )
    )
    from matplotlib.figure import Figure

    from hlip.experiments.output import save_png
    from hlip.plotting.cassie_plots import plot_push_bars

    fig = Figure(figsize=(6.4, 3.6), layout="constrained")
    ax = fig.add_subplot()
    plot_push_bars(ax, results, directions, pulse_s=settings.pulse_s)
    vx, vy = settings.velocity
    ax.set_title(
        f"Push robustness while walking at ({vx:g}, {vy:g}) m/s: {settings.pulse_s:g} s pulse at "
        f"t = {settings.push_time_s:g} s, {settings.step_n:g} N resolution",
        fontsize=8,
    )
    ax.legend(fontsize=8)
    png = save_png(fig, out_dir, "cassie_push", quick)
    return [png, js]


FIGURES: dict[str, Callable[..., list[Path]]] = {"cassie_push": make_cassie_push}
