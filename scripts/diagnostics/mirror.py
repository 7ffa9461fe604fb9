"""Mirror symmetry of Cassie's walk (issue 9): ``model`` lists the model's left/right asymmetries,
``run SAG COR VX VY`` runs a command against its mirror tick by tick (hlip.experiments.mirror, whose
docstring has the examples).

    .venv/bin/python scripts/diagnostics/mirror.py model [--symmetric-model]
    .venv/bin/python scripts/diagnostics/mirror.py run p1 p1 0 0.3 --mirror-start --symmetric-model
    .venv/bin/python scripts/diagnostics/mirror.py run p1 p1 0 0.3 --set first_stance=left --b-first left
"""

from __future__ import annotations

import argparse
import json

from hlip.cli_config import parse_assignment
from hlip.config import set_dotted
from hlip.experiments.mirror import mirror_map, model_asymmetries, run_pair, symmetrised_model
from hlip.robots.cassie.model import load_model
from hlip.sim.walk import WalkConfig


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    sub = ap.add_subparsers(dest="cmd", required=True)
    mp = sub.add_parser("model", help="the model's left/right asymmetries")
    mp.add_argument("--symmetric-model", action="store_true", help="check the symmetrised copy")
    r = sub.add_parser("run", help="a command against its mirror, per tick")
    r.add_argument("sagittal")
    r.add_argument("coronal")
    r.add_argument("vx", type=float)
    r.add_argument("vy", type=float)
    r.add_argument(
        "--b-first",
        default=None,
        choices=["left", "right", "command-side"],
        help="the mirror run's first stance (default: the other leg than A's)",
    )
    r.add_argument("--mirror-start", action="store_true", help="start both from a mirror-symmetric home")
    r.add_argument("--b-set", action="append", default=[], metavar="KEY=VALUE", help="for B only")
    r.add_argument("--symmetric-model", action="store_true", help="on an in-memory symmetrised model")
    r.add_argument("--duration", type=float, default=10.0)
    r.add_argument("--set", action="append", default=[], metavar="KEY=VALUE")
    args = ap.parse_args(argv)
    if args.cmd == "model":
        m = load_model()
        if args.symmetric_model:
            m = symmetrised_model(m)
        rows = model_asymmetries(m)
        mm = mirror_map(m)
        print(json.dumps({"hinge_sign": dict(zip(mm.hinge_names, mm.hinge_sign.tolist(), strict=True))}))
        for row in sorted(rows, key=lambda r: -r["size"]):
            print(json.dumps(row))
        print(json.dumps({"asymmetric_quantities": len(rows)}))
        return 0
    cfg = WalkConfig(
        sagittal=args.sagittal, coronal=args.coronal, velocity=(args.vx, args.vy), duration=args.duration
    )
    for key, value in (parse_assignment(a) for a in args.set):
        cfg = set_dotted(cfg, key, value)
    print(
        json.dumps(
            run_pair(
                cfg,
                args.b_first,
                args.mirror_start,
                args.symmetric_model,
                [parse_assignment(a) for a in args.b_set],
            )
        )
    )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
