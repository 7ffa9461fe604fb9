"""``hlip orbit`` / ``hlip stabilize`` against an independent derivation, and the CLI's error contract."""

from __future__ import annotations

import json
import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from _hlip_ref import lam_of, p1_reference, p2_reference, step_ivp
from hlip.cli import main

TOL = 1e-6


def run(capsys: pytest.CaptureFixture[str], *argv: str) -> tuple[int, str, str]:
    code = main(list(argv))
    out, err = capsys.readouterr()
    return code, out, err


def run_json(capsys: pytest.CaptureFixture[str], *argv: str) -> dict:
    code, out, err = run(capsys, *argv, "--json")
    assert code == 0, err
    return json.loads(out)


def _random_params(seed: int) -> dict[str, float]:
    rng = np.random.default_rng(seed)
    return {
        "z0": float(rng.uniform(0.4, 1.2)),
        "t_ssp": float(rng.uniform(0.15, 0.5)),
        "t_dsp": float(rng.uniform(0.0, 0.15)),
        "g": float(rng.uniform(9.0, 10.0)),
        "velocity": float(rng.uniform(-1.0, 1.0)),
        "x_minus": float(rng.uniform(-0.1, 0.15)),
    }


def _param_args(q: dict[str, float]) -> list[str]:
    return [
        "--z0",
        repr(q["z0"]),
        "--t-ssp",
        repr(q["t_ssp"]),
        "--t-dsp",
        repr(q["t_dsp"]),
        "--g",
        repr(q["g"]),
    ]


@pytest.mark.parametrize("seed", range(4))
def test_orbit_p1_json_matches_independent_solution(capsys: pytest.CaptureFixture[str], seed: int) -> None:
    q = _random_params(seed)
    d = run_json(capsys, "orbit", "p1", "--velocity", repr(q["velocity"]), *_param_args(q))
    lam = lam_of(q["z0"], q["g"])
    ref = p1_reference(lam, q["t_ssp"], q["t_dsp"], q["velocity"])
    assert d["orbit"] == "p1"
    assert d["velocity"] == pytest.approx(q["velocity"], abs=1e-15)
    assert d["lambda"] == pytest.approx(lam, abs=TOL)
    assert d["pre_impact"]["x"] == pytest.approx(ref["x_pre"], abs=TOL)
    assert d["pre_impact"]["v"] == pytest.approx(ref["v_pre"], abs=TOL)
    assert d["post_impact"]["x"] == pytest.approx(ref["x_post"], abs=TOL)
    assert d["post_impact"]["v"] == pytest.approx(ref["v_post"], abs=TOL)
    assert d["step_length"] == pytest.approx(ref["l"], abs=TOL)
    # slopes from the independent orbit: pre on v = sigma1 x; sigma1 sigma2 = lam^2
    assert d["sigma1"] == pytest.approx(ref["v_pre"] / ref["x_pre"], rel=1e-6)
    assert d["sigma1"] * d["sigma2"] == pytest.approx(lam**2, rel=1e-12)


@pytest.mark.parametrize("seed", range(4))
def test_orbit_p2_json_matches_independent_solution(capsys: pytest.CaptureFixture[str], seed: int) -> None:
    q = _random_params(100 + seed)
    d = run_json(
        capsys,
        "orbit",
        "p2",
        "--velocity",
        repr(q["velocity"]),
        "--x-minus",
        repr(q["x_minus"]),
        *_param_args(q),
    )
    lam = lam_of(q["z0"], q["g"])
    ref = p2_reference(lam, q["t_ssp"], q["t_dsp"], q["velocity"], q["x_minus"])
    assert d["orbit"] == "p2"
    L, R = d["left"], d["right"]
    assert L["pre_impact"]["x"] == pytest.approx(q["x_minus"], abs=1e-15)
    assert L["pre_impact"]["v"] == pytest.approx(ref["vl"], abs=TOL)
    assert R["pre_impact"]["x"] == pytest.approx(ref["xr"], abs=TOL)
    assert R["pre_impact"]["v"] == pytest.approx(ref["vr"], abs=TOL)
    assert L["step_length"] == pytest.approx(ref["ll"], abs=TOL)
    assert R["step_length"] == pytest.approx(ref["lr"], abs=TOL)
    assert L["post_impact"]["x"] == pytest.approx(ref["xl_post"], abs=TOL)
    assert R["post_impact"]["x"] == pytest.approx(ref["xr_post"], abs=TOL)
    assert L["post_impact"]["v"] == pytest.approx(ref["vr"], abs=TOL)
    assert R["post_impact"]["v"] == pytest.approx(ref["vl"], abs=TOL)
    # sigma2 and d2 from the two pre-impact states of the independent orbit (both on one line)
    sigma2 = (ref["vr"] - ref["vl"]) / (ref["xr"] - ref["xl"])
    assert d["sigma2"] == pytest.approx(sigma2, rel=1e-5)
    assert d["d2"] == pytest.approx(ref["vl"] - d["sigma2"] * ref["xl"], abs=TOL)


@pytest.mark.parametrize("flag", ["--step-asymmetry", "--step-width"])
def test_orbit_p2_step_asymmetry(capsys: pytest.CaptureFixture[str], flag: str) -> None:
    d = run_json(capsys, "orbit", "p2", "--velocity", "0.2", flag, "0.15")
    assert d["step_asymmetry"] == pytest.approx(0.15, abs=1e-12)
    assert d["right"]["step_length"] - d["left"]["step_length"] == pytest.approx(0.3, abs=1e-12)
    assert d["left"]["step_length"] + d["right"]["step_length"] == pytest.approx(2 * 0.2 * 0.4, abs=1e-12)


def _reference_rollout(kind: str, q: dict[str, float], K: float, x0: float, v0: float, n: int) -> list[tuple]:
    """The seed laws (Eq. 13 / Eq. 19) written out here, iterated on the integrated dynamics."""
    lam = lam_of(q["z0"], q["g"])
    ts, td, vd = q["t_ssp"], q["t_dsp"], q["velocity"]
    h = 0.5 * lam * ts
    s1, s2 = lam / math.tanh(h), lam * math.tanh(h)
    if kind == "p1":
        ref = p1_reference(lam, ts, td, vd)
        vstar = [ref["v_pre"], ref["v_pre"]]
    else:
        ref2 = p2_reference(lam, ts, td, vd, q["x_minus"])
        vstar = [ref2["vl"], ref2["vr"]]
        d2 = ref2["vl"] - s2 * q["x_minus"]
    out, x, v = [], x0, v0
    for k in range(n + 1):
        if kind == "p1":
            step = x + td * v + v / s1 + K * (v - vstar[k % 2])
        else:
            step = x + td * v + (v - d2) / s2 - K * (v - vstar[k % 2])
        out.append((x, v, step))
        x, v = step_ivp(lam, ts, td, x, v, step)
    return out


@pytest.mark.parametrize("kind", ["p1", "p2"])
@pytest.mark.parametrize("gain", ["deadbeat", "0.1"])
def test_stabilize_json_matches_reference(capsys: pytest.CaptureFixture[str], kind: str, gain: str) -> None:
    q = _random_params(7)
    extra = ["--x-minus", repr(q["x_minus"])] if kind == "p2" else []
    x0, v0, n = 0.07, -0.3, 6
    d = run_json(
        capsys,
        "stabilize",
        kind,
        "--velocity",
        repr(q["velocity"]),
        *extra,
        "--x0",
        repr(x0),
        "--v0",
        repr(v0),
        "--gain",
        gain,
        "--steps",
        str(n),
        *_param_args(q),
    )
    lam = lam_of(q["z0"], q["g"])
    kstar = 1.0 / (lam * math.sinh(lam * q["t_ssp"]))
    K = kstar if gain == "deadbeat" else float(gain)
    assert d["gain"] == pytest.approx(K, rel=1e-12)
    assert d["gain_range"] == pytest.approx([0.0, 2 * kstar], rel=1e-12)
    assert len(d["steps"]) == n + 1
    assert d["steps"][0]["x"] == x0 and d["steps"][0]["v"] == v0
    assert d["steps"][0]["stance"] == "left"
    ref = _reference_rollout(kind, q, K, x0, v0, n)
    for s, (x, v, step) in zip(d["steps"], ref, strict=True):
        assert s["x"] == pytest.approx(x, abs=TOL)
        assert s["v"] == pytest.approx(v, abs=TOL)
        assert s["step_length"] == pytest.approx(step, abs=TOL)
    if gain == "deadbeat":  # one step to the velocity, two to the position
        tgt = d["target_pre_impact"]
        assert d["steps"][1]["v"] == pytest.approx(tgt["right"]["v"], abs=1e-9)
        assert d["steps"][2]["x"] == pytest.approx(tgt["left"]["x"], abs=1e-9)


def test_stabilize_zero_steps(capsys: pytest.CaptureFixture[str]) -> None:
    d = run_json(capsys, "stabilize", "p1", "--x0", "0.1", "--v0", "0.2", "--steps", "0")
    assert len(d["steps"]) == 1 and d["steps"][0]["x"] == 0.1


@pytest.mark.parametrize("gain", ["-0.05", "0.5", "0"])
def test_gain_outside_range_warns_once(capsys: pytest.CaptureFixture[str], gain: str) -> None:
    code, out, err = run(
        capsys, "stabilize", "p1", "--x0", "0", "--v0", "0.1", "--gain", gain, "--steps", "3", "--json"
    )
    assert code == 0
    lines = err.strip().splitlines()
    assert len(lines) == 1 and "warning" in lines[0] and "range" in lines[0]
    assert len(json.loads(out)["steps"]) == 4


def test_gain_inside_range_is_silent(capsys: pytest.CaptureFixture[str]) -> None:
    code, _, err = run(capsys, "stabilize", "p2", "--x0", "0", "--v0", "0.1", "--gain", "0.2", "--json")
    assert code == 0 and err == ""


@pytest.mark.parametrize(
    ("argv", "needle"),
    [
        (["orbit", "p1", "--z0", "0"], "'0'"),
        (["orbit", "p1", "--z0", "-0.8"], "'-0.8'"),
        (["orbit", "p2", "--t-ssp", "0"], "'0'"),
        (["stabilize", "p1", "--x0", "0", "--v0", "0", "--t-ssp", "-1"], "'-1'"),
        (["orbit", "p1", "--t-dsp", "-0.01"], "'-0.01'"),
        (["orbit", "p1", "--g", "abc"], "'abc'"),
        (["orbit", "p3"], "'p3'"),
        (["stabilize", "p4", "--x0", "0", "--v0", "0"], "'p4'"),
        (["orbit", "p1", "--velocity", "fast"], "'fast'"),
        (["orbit", "p1", "--velocity", "nan"], "'nan'"),
        (["stabilize", "p1", "--x0", "zero", "--v0", "0"], "'zero'"),
        (["stabilize", "p1", "--x0", "0", "--v0", "0", "--steps", "-1"], "'-1'"),
        (["stabilize", "p1", "--x0", "0", "--v0", "0", "--steps", "2.5"], "'2.5'"),
        (["stabilize", "p2", "--x0", "0", "--v0", "0", "--gain", "big"], "'big'"),
        (["orbit", "p1", "--t-ssp", "1000"], "350"),
        (["orbit", "p1", "--velocity", "1e308"], "'1e308'"),
        (["stabilize", "p1", "--x0", "0", "--v0", "-1e7"], "'-1e7'"),
        (["orbit", "p1", "--z0", "-1e-3"], "'-1e-3'"),
        (["orbit", "p1", "--g", "1e308", "--z0", "1e-308"], "350"),
        (["orbit", "p2", "--x-minus", "0.1", "--step-asymmetry", "0.1"], "not allowed with"),
    ],
)
def test_bad_input_exits_2_with_one_line(
    capsys: pytest.CaptureFixture[str], argv: list[str], needle: str
) -> None:
    with pytest.raises(SystemExit) as exc:  # argparse-level errors exit from the parser
        code = main(argv)
        raise SystemExit(code)
    assert exc.value.code == 2
    out, err = capsys.readouterr()
    assert out == ""
    lines = err.splitlines()
    assert len(lines) == 1, err
    assert lines[0].startswith("hlip: error:")
    assert needle in lines[0]
    assert "Traceback" not in err
    # the valid range or set is named
    assert any(
        w in lines[0] for w in (">", "choose from", "integer in", "real number", "<=", "not allowed")
    ), lines[0]


def test_human_readable_output(capsys: pytest.CaptureFixture[str]) -> None:
    code, out, _ = run(capsys, "orbit", "p1", "--velocity", "0.5")
    assert code == 0 and "P1 orbit" in out and "pre-impact" in out and "step length" in out
    code, out, _ = run(capsys, "orbit", "p2", "--velocity", "0.1", "--x-minus", "0.02")
    assert code == 0 and "left stance" in out and "right stance" in out and "d2" in out
    code, out, _ = run(capsys, "stabilize", "p2", "--x0", "0", "--v0", "0", "--steps", "2")
    assert code == 0 and len([ln for ln in out.splitlines() if ln.strip()[:1].isdigit()]) == 3


def test_help_documents_defaults(capsys: pytest.CaptureFixture[str]) -> None:
    with pytest.raises(SystemExit) as exc:
        main(["stabilize", "p1", "--help"])
    assert exc.value.code == 0
    out = capsys.readouterr().out
    for text in (
        "--z0",
        "default 0.8",
        "--t-ssp",
        "default 0.35",
        "--t-dsp",
        "default 0.05",
        "--g",
        "default 9.81",
        "deadbeat",
        "--steps",
    ):
        assert text in out


def test_installed_entry_point_subprocess() -> None:
    exe = Path(sys.executable).with_name("hlip")
    cmd = [str(exe)] if exe.exists() else [sys.executable, "-m", "hlip.cli"]
    r = subprocess.run(
        [*cmd, "orbit", "p1", "--velocity", "0.5", "--json"], capture_output=True, text=True, timeout=60
    )
    assert r.returncode == 0, r.stderr
    d = json.loads(r.stdout)
    lam = math.sqrt(9.81 / 0.8)
    ref = p1_reference(lam, 0.35, 0.05, 0.5)
    assert d["pre_impact"]["v"] == pytest.approx(ref["v_pre"], abs=TOL)
    r = subprocess.run(
        [sys.executable, "-m", "hlip.cli", "orbit", "p1", "--z0", "-1"],
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert r.returncode == 2 and len(r.stderr.splitlines()) == 1 and "Traceback" not in r.stderr


def test_negative_numbers_in_scientific_notation(capsys: pytest.CaptureFixture[str]) -> None:
    """argparse alone would read '-1e-2' as an option; the H-LIP commands accept it as a number."""
    d = run_json(capsys, "orbit", "p2", "--velocity", "-1e-1", "--x-minus", "-1e-2")
    assert d["velocity"] == -0.1 and d["left"]["pre_impact"]["x"] == -0.01
    d = run_json(
        capsys, "stabilize", "p1", "--x0", "-2E-2", "--v0", "-5e-1", "--steps", "1", "--gain", "1e-1"
    )
    assert d["steps"][0]["x"] == -0.02 and d["steps"][0]["v"] == -0.5 and d["gain"] == 0.1


def test_overflowing_rollout_is_one_line_error(capsys: pytest.CaptureFixture[str]) -> None:
    code, out, err = run(
        capsys, "stabilize", "p1", "--x0", "1", "--v0", "1", "--gain", "1e6", "--steps", "3000"
    )
    assert code == 1 and out == ""
    lines = err.splitlines()
    assert (
        len(lines) == 2
        and "warning" in lines[0]
        and lines[1].startswith("hlip: error:")
        and "overflow" in lines[1]
    )
