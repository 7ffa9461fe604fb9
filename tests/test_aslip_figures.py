"""aSLIP figure makers (quick mode): every registered figure writes a PNG and its data."""

from __future__ import annotations

import csv
import itertools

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
    for name in (
        "fig4b",
        "fig5a",
        "fig5b",
        "fig5c",
        "fig5d",
        "fig5e",
        "fig5f",
        "aslip_leg_spring",
        "aslip_mismatch",
    ):
        assert name in reg


@pytest.mark.parametrize("name", sorted(FIGURES))
def test_png_and_data_written(outputs, name):
    paths = outputs[name]
    png = [p for p in paths if p.suffix == ".png"]
    assert len(png) == 1 and png[0].stat().st_size > 5000
    with Image.open(png[0]) as im:
        assert im.size[0] > 200 and im.size[1] > 150
    assert any(p.suffix in (".csv", ".json") and p.stat().st_size > 100 for p in paths)


def test_sweep_data_default_within_2_percent_plain_biased(outputs):
    (csv_path,) = [p for p in outputs["fig5e"] if p.suffix == ".csv"]
    with csv_path.open() as fh:
        rows = list(csv.DictReader(fh))
    key = ("hlip", "pushoff", "swing", "timing", "indexing", "flow")
    default_key = ("matched", "vertical", "vertical", "realised", "touchdown", "realised")
    default = [r for r in rows if tuple(r[k] for k in key) == default_key]
    plain = [
        r for r in rows if tuple(r[k] for k in key) == ("gait", "length", "length", "gait", "step", "gait")
    ]
    assert len(default) >= 3 and len(plain) == len(default) and len(rows) == 4 * len(default)
    for r in default:
        assert r["fell"] == "False" and abs(float(r["velocity_error"])) < 0.02
    t_ssp = [float(r["t_ssp"]) for r in default]  # seed Fig. 5(e): T_SSP falls with the speed
    assert all(a > b for a, b in itertools.pairwise(t_ssp)) and t_ssp[0] - t_ssp[-1] > 5e-3
    assert float(plain[-1]["velocity_error"]) < -0.05  # 0.9 m/s: the plain controller's bias


def test_mismatch_terms_add_up_to_the_first_order_prediction(outputs):
    (csv_path,) = [p for p in outputs["aslip_mismatch"] if p.suffix == ".csv"]
    with csv_path.open() as fh:
        rows = list(csv.DictReader(fh))
    assert {(r["hlip"], r["pushoff"]) for r in rows} == {
        ("gait", "length"),
        ("matched", "length"),
        ("gait", "vertical"),
        ("matched", "vertical"),
    }
    for r in rows:
        terms = sum(float(r[f"err_{n}"]) for n in ("dsp", "timing", "ssp", "period"))
        assert terms == pytest.approx(float(r["err_predicted"]), abs=1e-9)  # CSV: 10 digits
        if float(r["v_d"]) < 0.15:  # first order is exact at low speed
            assert float(r["err_predicted"]) == pytest.approx(float(r["velocity_error"]), abs=2e-3)
