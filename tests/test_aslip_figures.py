"""aSLIP figure makers (quick mode): every registered figure writes a PNG and its data."""

from __future__ import annotations

import csv

import pytest
from PIL import Image

from hlip.experiments import figure_registry
from hlip.experiments.aslip_figures import FIGURES


@pytest.fixture(scope="module")
def outputs(tmp_path_factory):
    root = tmp_path_factory.mktemp("figs")
    mp = pytest.MonkeyPatch()
    mp.setenv("HLIP_CACHE_DIR", str(root / "cache"))
    out = {name: make(root / "out", quick=True) for name, make in FIGURES.items()}
    mp.undo()
    return out


def test_registered():
    reg = figure_registry()
    for name in ("fig4b", "fig5a", "fig5b", "fig5c", "fig5d", "fig5e", "fig5f", "aslip_leg_spring"):
        assert name in reg


@pytest.mark.parametrize("name", sorted(FIGURES))
def test_png_and_data_written(outputs, name):
    paths = outputs[name]
    png = [p for p in paths if p.suffix == ".png"]
    assert len(png) == 1 and png[0].stat().st_size > 5000
    with Image.open(png[0]) as im:
        assert im.size[0] > 200 and im.size[1] > 150
    assert any(p.suffix in (".csv", ".json") and p.stat().st_size > 100 for p in paths)


def test_sweep_data_is_within_10_percent(outputs):
    (csv_path,) = [p for p in outputs["fig5e"] if p.suffix == ".csv"]
    with csv_path.open() as fh:
        rows = list(csv.DictReader(fh))
    assert len(rows) >= 3
    for r in rows:
        assert r["fell"] == "False" and abs(float(r["velocity_error"])) < 0.10
