"""``hlip figures`` for the H-LIP figures (quick mode): PNG + data + manifest, and the data's content."""

from __future__ import annotations

import csv
import json
from collections import defaultdict
from pathlib import Path

import numpy as np
import pytest

from hlip import HLIPParams, p1_orbit
from hlip.cli import main
from hlip.experiments import figure_registry
from hlip.experiments.hlip_figures import FIGURE_PARAMS, FIGURES, P1_VELOCITIES

PNG_MAGIC = b"\x89PNG\r\n\x1a\n"
HLIP_FIGURES = ["fig2b", "fig2c", "fig2d", "fig3a", "fig3b", "fig3c", "fig3d"]


def _rows(path: Path) -> list[dict[str, str]]:
    with path.open() as fh:
        return list(csv.DictReader(fh))


@pytest.fixture(scope="module")
def quick_out(tmp_path_factory: pytest.TempPathFactory) -> Path:
    out = tmp_path_factory.mktemp("figs")
    assert main(["figures", "--quick", "--out", str(out), *HLIP_FIGURES]) == 0
    return out


def test_registry_has_the_hlip_figures() -> None:
    assert list(FIGURES) == HLIP_FIGURES
    reg = figure_registry()
    assert all(name in reg for name in HLIP_FIGURES)


def test_quick_mode_writes_png_data_and_manifest(quick_out: Path) -> None:
    manifest = json.loads((quick_out / "manifest.json").read_text())
    assert manifest["quick"] is True and manifest["last_run"] == HLIP_FIGURES
    for name in HLIP_FIGURES:
        files = manifest["figures"][name]["files"]
        assert f"{name}.png" in files and f"{name}.csv" in files
        png = quick_out / f"{name}.png"
        assert png.read_bytes()[:8] == PNG_MAGIC and png.stat().st_size > 5_000
        assert len(_rows(quick_out / f"{name}.csv")) > 10


def test_fig2c_data_lies_on_the_p1_orbital_lines(quick_out: Path) -> None:
    p: HLIPParams = FIGURE_PARAMS
    arcs: dict[str, list[tuple[float, float]]] = defaultdict(list)
    for r in _rows(quick_out / "fig2c.csv"):
        if r["kind"] == "ssp":
            arcs[r["series"]].append((float(r["x_m"]), float(r["xdot_mps"])))
    assert sorted(arcs) == sorted(f"vd={v:g}" for v in P1_VELOCITIES)
    for vd in P1_VELOCITIES:
        pts = np.array(arcs[f"vd={vd:g}"])
        (x0, v0), (x1, v1) = pts[0], pts[-1]
        assert v0 == pytest.approx(-p.sigma1 * x0, abs=1e-8)  # post-impact on v = -sigma1 x
        assert v1 == pytest.approx(p.sigma1 * x1, abs=1e-8)  # pre-impact on v = sigma1 x
        assert v1 == pytest.approx(p1_orbit(p, vd).states.v_pre, abs=1e-8)


def test_fig3c_gain_study_data(quick_out: Path) -> None:
    """Deadbeat row reaches the orbit in 2 steps; the K outside (0, 2K*) grows."""
    p = FIGURE_PARAMS
    rows = _rows(quick_out / "fig3c.csv")
    by_f: dict[float, list[dict[str, str]]] = defaultdict(list)
    for r in rows:
        by_f[float(r["gain_factor"])].append(r)
    o = p1_orbit(p, 0.5).states
    db = by_f[1.0]
    assert float(db[1]["v_pre_mps"]) == pytest.approx(o.v_pre, abs=1e-8)
    assert float(db[2]["x_pre_m"]) == pytest.approx(o.x_pre, abs=1e-8)
    out = by_f[max(by_f)]
    assert float(out[0]["gain_s"]) > p.gain_range[1]
    errs = np.array([abs(float(r["v_pre_mps"]) - o.v_pre) for r in out])
    factor = abs(1 - max(by_f) * p.deadbeat_gain * p.lam * np.sinh(p.lam * p.t_ssp))  # |1 - 2.1| = 1.1
    assert factor > 1
    assert np.allclose(errs[1:] / errs[:-1], factor, rtol=1e-6)


def test_unknown_figure_and_list(capsys: pytest.CaptureFixture[str], tmp_path: Path) -> None:
    assert main(["figures", "--out", str(tmp_path), "nope"]) == 2
    err = capsys.readouterr().err.splitlines()
    assert len(err) == 1 and "'nope'" in err[0] and "fig2b" in err[0] and "fig3d" in err[0]
    assert not (tmp_path / "manifest.json").exists()
    assert main(["figures", "--list"]) == 0
    assert capsys.readouterr().out.split()[: len(HLIP_FIGURES)] == HLIP_FIGURES


def test_manifest_keeps_other_entries(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["figures", "--quick", "--out", str(tmp_path), "fig3c"]) == 0
    assert main(["figures", "--quick", "--out", str(tmp_path), "fig3d"]) == 0
    progress = capsys.readouterr().err
    assert "fig3c" in progress and "fig3d" in progress and "done" in progress
    m = json.loads((tmp_path / "manifest.json").read_text())
    assert set(m["figures"]) == {"fig3c", "fig3d"} and m["last_run"] == ["fig3d"]


def test_fig2b_curves_follow_the_ssp_flow(quick_out: Path) -> None:
    """Phase-portrait curves run forward in time (x grows where xdot > 0) at constant E (Eq. 5)."""
    p = FIGURE_PARAMS
    curves: dict[str, list[tuple[float, float]]] = defaultdict(list)
    for r in _rows(quick_out / "fig2b.csv"):
        curves[r["segment"]].append((float(r["x_m"]), float(r["xdot_mps"])))
    assert len(curves) >= 8
    for pts in curves.values():
        a = np.array(pts)
        dx, v_mid = np.diff(a[:, 0]), 0.5 * (a[1:, 1] + a[:-1, 1])
        moving = np.abs(v_mid) > 1e-3
        assert np.all(np.sign(dx[moving]) == np.sign(v_mid[moving]))
        e = a[:, 1] ** 2 - p.lam**2 * a[:, 0] ** 2
        assert np.ptp(e) < 1e-6 * (1 + np.abs(e).max())
