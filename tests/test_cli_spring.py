"""No silent change of physics: the aSLIP leg spring is chosen by --spring; without the Cassie model
``identified`` exits 2 with a one-line hint instead of falling back to the constant spring."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

from hlip.aslip.model import ConstantLegSpring
from hlip.errors import InvalidParameter
from hlip.robots.cassie.leg_spring import SPRINGS, cassie_aslip_params

_HLIP = Path(sys.executable).with_name("hlip")
_CMD = [str(_HLIP)] if _HLIP.is_file() else [sys.executable, "-m", "hlip.cli"]


def test_spring_choices() -> None:
    assert SPRINGS == ("identified", "constant")
    assert isinstance(cassie_aslip_params("constant").spring, ConstantLegSpring)
    assert not isinstance(cassie_aslip_params("identified").spring, ConstantLegSpring)
    with pytest.raises(InvalidParameter, match="'identified' or 'constant'"):
        cassie_aslip_params("stiff")


@pytest.mark.parametrize(
    "argv",
    [
        ["aslip", "walk", "--velocity", "0.5", "--duration", "3"],
        ["aslip", "optimize", "--spring", "identified"],
        ["aslip", "sweep", "--velocities", "0.5"],
    ],
)
def test_identified_without_the_model_exits_2_with_a_hint(tmp_path: Path, argv: list[str]) -> None:
    env = {**os.environ, "MENAGERIE_ROOT": str(tmp_path), "HLIP_CACHE_DIR": str(tmp_path / "cache")}
    r = subprocess.run([*_CMD, *argv], capture_output=True, text=True, timeout=300, env=env)
    assert r.returncode == 2, r.stderr
    assert r.stdout == ""
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("hlip: error: "), r.stderr
    assert "MENAGERIE_ROOT" in lines[0] and "--spring constant" in lines[0]
    assert "--model" not in lines[0]  # aSLIP commands have no --model
    assert not (tmp_path / "cache").exists()  # nothing optimized or cached
