"""Writing experiment outputs: figures as palette PNGs and their data as CSV (shared by every figure).

Each file is written under a temporary name and renamed into place when complete
(:func:`hlip.cli_outputs.atomic_output`), so an interrupted ``hlip figures`` leaves every file
either complete or absent."""

from __future__ import annotations

import csv
import io
from collections.abc import Iterable, Sequence
from pathlib import Path

from matplotlib.figure import Figure
from PIL import Image

from hlip.cli_outputs import atomic_output

__all__ = ["figure_dpi", "save_png", "write_csv"]


def figure_dpi(quick: bool) -> int:
    """Resolution of saved figures [dots per inch]: lower in ``quick`` mode (tests)."""
    return 70 if quick else 120


def save_png(fig: Figure, out_dir: Path, name: str, quick: bool) -> Path:
    """Save ``fig`` as ``out_dir/name.png`` and return the path.

    Line art: a 256-colour palette keeps the look and makes the file about 3x smaller.
    """
    out_dir.mkdir(parents=True, exist_ok=True)
    path = out_dir / f"{name}.png"
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=figure_dpi(quick), bbox_inches="tight")
    with Image.open(buf) as im, atomic_output(path) as tmp:
        im.convert("RGB").quantize(colors=256, dither=Image.Dither.NONE).save(tmp, optimize=True)
    return path


def write_csv(out_dir: Path, name: str, header: Sequence[str], rows: Iterable[Sequence[object]]) -> Path:
    """Write ``out_dir/name.csv`` (floats with 10 significant digits) and return the path."""
    out_dir.mkdir(parents=True, exist_ok=True)
    path = out_dir / f"{name}.csv"
    with atomic_output(path) as tmp, tmp.open("w", newline="") as fh:
        writer = csv.writer(fh)
        writer.writerow(header)
        for row in rows:
            writer.writerow([f"{c:.10g}" if isinstance(c, float) else c for c in row])
    return path
