"""``hlip sweep``: any grid of walks on a local process pool or a Ray cluster, resumable.

A spec (:mod:`hlip.sweep.spec`) names a base config and the axes or cases to vary; every case is
resolved and validated before anything runs. An executor (:mod:`hlip.sweep.executor`: the local
:class:`~hlip.sweep.executor.ProcessPool`, the in-process :class:`~hlip.sweep.executor.Inline`;
:mod:`hlip.sweep.ray_backend`: Ray) runs each case through a case runner (:mod:`hlip.sweep.runner`,
default one :func:`hlip.sim.walk.run_walk`), and :func:`~hlip.sweep.run.run_sweep` appends one
durable row per finished case to ``DIR/results.jsonl`` (:mod:`hlip.sweep.results`); ``--resume``
skips the recorded config hashes. :mod:`hlip.sweep.report` prints the status table and draws the
pass map. The command line is :mod:`hlip.apps.sweep_cli`; the studies of :mod:`hlip.experiments`
(figure ``envelope``, the push study) run on these executors. See docs/sweeps.md.
"""

from __future__ import annotations

from hlip.sweep.executor import Executor, Inline, Outcome, ProcessPool, TaskFailure, default_jobs
from hlip.sweep.report import format_report, pass_map_figure, pass_map_panels, summarize, write_pass_map
from hlip.sweep.results import ResultsWriter, read_rows, results_path
from hlip.sweep.run import SweepOutcome, check_out_dir, execute_case, run_sweep
from hlip.sweep.runner import RUNNERS, STATUSES, CaseRunner, WalkRunner, get_runner
from hlip.sweep.spec import Case, SweepSpec, load_spec, parse_spec

__all__ = [
    "RUNNERS",
    "STATUSES",
    "Case",
    "CaseRunner",
    "Executor",
    "Inline",
    "Outcome",
    "ProcessPool",
    "ResultsWriter",
    "SweepOutcome",
    "SweepSpec",
    "TaskFailure",
    "WalkRunner",
    "check_out_dir",
    "default_jobs",
    "execute_case",
    "format_report",
    "get_runner",
    "load_spec",
    "parse_spec",
    "pass_map_figure",
    "pass_map_panels",
    "read_rows",
    "results_path",
    "run_sweep",
    "summarize",
    "write_pass_map",
]
