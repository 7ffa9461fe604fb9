"""The Cassie benchmark scripts run and print what the docs and other scripts read.

``benchmarks/`` is not imported by the package, so nothing else would notice a script that stops
running (``bench_tick_python.py`` raised at its end for a round when the step law moved into a
compiled call) or a key that scripts read going missing (issue 12 keeps
``ratio_median_tick_over_mj_step`` and ``realtime_factor``). Short runs, no timing asserted.
"""

from __future__ import annotations

import json
import re
import subprocess
import sys
from pathlib import Path

_BENCH = Path(__file__).resolve().parents[1] / "benchmarks"


def _run(script: str, *args: str) -> str:
    r = subprocess.run(
        [sys.executable, str(_BENCH / script), *args], capture_output=True, text=True, timeout=600
    )
    assert r.returncode == 0, r.stderr[-2000:]
    return r.stdout


def test_bench_cassie_json_keys() -> None:
    """``bench_cassie.py --json`` (0.5 s): the keys scripts read, with a tick per 0.5 ms step and
    ratios that are the quotients of the medians they name."""
    d = json.loads(_run("bench_cassie.py", "--duration", "0.5", "--json"))
    for key in ("ratio_median_tick_over_mj_step", "realtime_factor", "ratio_p99_tick_over_mj_step_only"):
        assert d[key] > 0.0, key
    assert d["ticks"] == 1000
    assert d["eliminate_contacts"] is False  # (the default: wbc.solver.eliminate_contacts)
    ratio = d["controller"]["median_us"] / d["mj_step_only"]["median_us"]
    assert abs(d["ratio_median_tick_over_mj_step_only"] - ratio) <= 1e-9 * ratio


def test_bench_tick_python_classes() -> None:
    """``bench_tick_python.py`` (3 s: standing, then the first steps): the per-block table, both
    SSP lists (ticks with and without the step law, every ``planner.decimation``-th SSP tick
    being one of the first) and the slowest-1 % table with the domain switches."""
    out = _run("bench_tick_python.py", "--duration", "3")
    assert re.search(r"^ticks 6000,", out, re.M)
    m_with = re.search(r"SSP ticks with the step law: (\d+)", out)
    m_without = re.search(r"SSP ticks without the step law: (\d+)", out)
    assert m_with and m_without
    n_with, n_without = int(m_with.group(1)), int(m_without.group(1))
    assert n_with > 0 and n_without > 0
    assert 0.2 <= n_with / (n_with + n_without) <= 0.3  # (decimation 4: a quarter of the SSP ticks)
    assert re.search(r"^\s+switch\s+\d+ /", out, re.M)


def test_bench_noise_floor_units() -> None:
    """``bench_noise_floor.py --json`` (2000 calls): each fixed unit calibrated near its target
    duration (within a factor 2: the calibration's own timing is noisy) and its percentiles
    ordered."""
    d = json.loads(_run("bench_noise_floor.py", "--ticks", "2000", "--work-us", "10", "30", "--json"))
    assert d["ticks"] == 2000 and [u["target_us"] for u in d["units"]] == [10.0, 30.0]
    for u in d["units"]:
        assert 0.5 * u["target_us"] <= u["median_us"] <= 2.0 * u["target_us"]
        assert u["median_us"] <= u["p90_us"] <= u["p99_us"]
        assert u["p99_over_median"] == u["p99_us"] / u["median_us"]
