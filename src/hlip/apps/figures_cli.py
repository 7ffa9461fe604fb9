"""``hlip figures``: regenerate the paper's figures from the registry (:func:`figure_registry`).

``hlip figures [--out DIR] [--quick] [--list] [NAME ...]`` runs the named figures (all when none is
named) in registry order, prints one progress line per figure on stderr and writes, per figure, a PNG
and its data (CSV or JSON) into DIR (default ``out/figures``), plus ``manifest.json`` next to them: the
hlip version, the mode (quick or full), and per figure the files written, the wall time and the UTC
time it was made. Entries of figures not run this time are kept from an existing manifest.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from datetime import UTC, datetime
from pathlib import Path
from typing import Any

from hlip.errors import InvalidParameter
from hlip.experiments import figure_registry

__all__ = ["DEFAULT_OUT", "MANIFEST_NAME", "register", "run_figures"]

DEFAULT_OUT = Path("out/figures")
MANIFEST_NAME = "manifest.json"


def _read_manifest(path: Path) -> dict[str, Any]:
    try:
        data = json.loads(path.read_text())
    except (OSError, ValueError):
        return {}
    return data if isinstance(data, dict) else {}


def _versions() -> dict[str, str]:
    import matplotlib
    import numpy
    import scipy

    return {
        "python": sys.version.split()[0],
        "numpy": numpy.__version__,
        "scipy": scipy.__version__,
        "matplotlib": matplotlib.__version__,
    }


def run_figures(names: list[str], out_dir: Path, *, quick: bool = False) -> dict[str, Any]:
    """Make the figures ``names`` (all registered ones if empty) into ``out_dir``; return the manifest.

    Raises :class:`~hlip.errors.InvalidParameter` naming the valid figures for an unknown name.
    """
    registry = figure_registry()
    unknown = [n for n in names if n not in registry]
    if unknown:
        raise InvalidParameter("figure", unknown[0], "one of " + ", ".join(registry))
    selected = [n for n in registry if n in names] if names else list(registry)
    out_dir.mkdir(parents=True, exist_ok=True)
    manifest_path = out_dir / MANIFEST_NAME
    previous = _read_manifest(manifest_path)
    figures: dict[str, Any] = (
        dict(previous.get("figures", {})) if isinstance(previous.get("figures"), dict) else {}
    )
    from hlip import __version__

    for i, name in enumerate(selected, 1):
        sys.stderr.write(f"[{i}/{len(selected)}] {name} ...\n")
        sys.stderr.flush()
        t0 = time.perf_counter()
        paths = registry[name](out_dir, quick=quick)
        dt = time.perf_counter() - t0
        rel = [str(Path(p).resolve().relative_to(out_dir.resolve())) for p in paths]
        maker = registry[name]
        doc = (maker.__doc__ or "").strip().splitlines()
        figures[name] = {
            "description": doc[0] if doc else "",
            "maker": f"{maker.__module__}.{maker.__qualname__}",
            "files": rel,
            "seconds": round(dt, 3),
            "quick": quick,
            "made_utc": datetime.now(UTC).isoformat(timespec="seconds"),
        }
        sys.stderr.write(f"[{i}/{len(selected)}] {name} done in {dt:.2f} s: {', '.join(rel)}\n")
    manifest = {
        "hlip_version": __version__,
        "command": "hlip figures",
        "out_dir": str(out_dir),
        "quick": quick,
        "versions": _versions(),
        "last_run": selected,
        "figures": {k: figures[k] for k in sorted(figures)},
    }
    from hlip.cli_outputs import atomic_output

    with atomic_output(manifest_path) as tmp:
        tmp.write_text(json.dumps(manifest, indent=2) + "\n")
    return manifest


def _cmd_figures(args: argparse.Namespace) -> int:
    if args.list:
        for name in figure_registry():
            print(name)
        return 0
    from hlip.cli_outputs import check_output_dir

    out = check_output_dir(args.out, "--out")
    run_figures(list(args.names), out, quick=args.quick)
    sys.stderr.write(f"wrote {out / MANIFEST_NAME}\n")
    return 0


def register(sub: Any) -> None:
    """Add ``figures`` to the ``hlip`` subparsers ``sub``."""
    p = sub.add_parser(
        "figures",
        help="regenerate the paper's figures (PNG + data + manifest.json)",
        description="Regenerate the paper's figures from the figure registry: a PNG and its data (CSV "
        "or JSON) per figure and a manifest.json in the output folder.",
    )
    p.add_argument("names", nargs="*", metavar="NAME", help="figures to make (default: all; see --list)")
    p.add_argument("--out", default=str(DEFAULT_OUT), help=f"output folder (default {DEFAULT_OUT})")
    p.add_argument("--quick", action="store_true", help="fewer samples and lower resolution (fast)")
    p.add_argument("--list", action="store_true", help="print the registered figure names and exit")
    p.set_defaults(func=_cmd_figures)
