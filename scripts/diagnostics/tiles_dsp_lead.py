"""One 10 s tile run of gait 1 (sP1-cP2, (0.2, 0) m/s, noisy sensors, sensor seed = tile seed) with
the DSP leading leg's rule and the SSP touchdown blend set (``planner.aslip_mapping.dsp_lead``,
``touchdown_blend``; docs/estimation.md, *Touchdown on the tiles*, branch tiles6): prints one JSON
line (fell, duration, steps, within 5 ms, missed, max delay [ms], final velocity [m/s]).

    MENAGERIE_ROOT=../shared/menagerie .venv/bin/python scripts/diagnostics/tiles_dsp_lead.py \\
        --seed 1 [--closed-loop] [--dsp-lead touchdown] [--touchdown-blend 1.0]
"""

from __future__ import annotations

import argparse
import dataclasses
import json

from hlip.experiments.estimation import EstimationEval, evaluate
from hlip.planner.config import PlannerConfig
from hlip.planner.leg_profile import AslipMapping
from hlip.robots.cassie.terrain import TerrainConfig
from hlip.sim.estimators.config import EstimatorConfig
from hlip.sim.walk import WalkConfig


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--closed-loop", action="store_true")
    p.add_argument("--dsp-lead", default="touchdown", choices=("profile", "touchdown"))
    p.add_argument("--touchdown-blend", type=float, default=1.0)
    p.add_argument("--duration", type=float, default=10.0)
    a = p.parse_args()
    mapping = AslipMapping(dsp_lead=a.dsp_lead, touchdown_blend=a.touchdown_blend)
    sensors = dataclasses.replace(EstimatorConfig().sensors, mode="noisy", seed=a.seed)
    ev = EstimationEval(
        walk=WalkConfig(
            sagittal="p1",
            coronal="p2",
            velocity=(0.2, 0.0),
            duration=a.duration,
            planner=PlannerConfig(aslip_mapping=mapping),
        ),
        terrain=TerrainConfig(seed=a.seed),
        estimator=EstimatorConfig(sensors=sensors),
        closed_loop=a.closed_loop,
    )
    out = evaluate(ev).to_json()
    td = out["touchdown"]
    row = {
        "seed": a.seed,
        "closed_loop": a.closed_loop,
        "dsp_lead": a.dsp_lead,
        "touchdown_blend": a.touchdown_blend,
        "fell": out["fell"],
        "duration_s": round(out["duration_s"], 3),
        "steps": td["steps"],
        "within_5ms": td["within_5ms"],
        "missed": len(td["missed"]),
        "max_delay_ms": td["max_delay_ms"],
        "final_velocity_m_s": [round(v, 3) for v in out["final_velocity_m_s"]],
    }
    print(json.dumps(row))


if __name__ == "__main__":
    main()
