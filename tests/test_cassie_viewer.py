"""``hlip cassie view``: keyboard commands, the no-display exit, and a short run under Xvfb."""

from __future__ import annotations

import io
import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

from hlip.apps import viewer
from hlip.apps.viewer import KEYS, NO_DISPLAY_MESSAGE, CommandState, has_display
from hlip.sim.walk import WalkConfig

ROOT = Path(__file__).resolve().parents[1]


def test_keys_change_the_command() -> None:
    s = CommandState()
    for _ in range(3):
        s.on_key(KEYS["up"])
    s.on_key(KEYS["left"])
    assert s.velocity == pytest.approx((0.15, 0.05), abs=1e-12)
    s.on_key(KEYS["right"])
    s.on_key(KEYS["right"])
    s.on_key(KEYS["down"])
    assert s.velocity == pytest.approx((0.10, -0.05), abs=1e-12)
    for _ in range(40):
        s.on_key(KEYS["up"])
    assert s.velocity[0] == pytest.approx(viewer.VELOCITY_LIMIT_M_S)  # clamped
    msg = s.on_key(KEYS["space"])
    assert s.velocity == (0.0, 0.0) and msg is not None and "(+0.00, +0.00)" in msg
    s.on_key(KEYS["sagittal"])
    assert (s.sagittal, s.coronal) == ("p1", "p2")
    s.on_key(KEYS["coronal"])
    s.on_key(KEYS["sagittal"])
    assert (s.sagittal, s.coronal) == ("p2", "p1")
    assert s.on_key(ord("Q")) is None  # other keys are the viewer's own
    s.on_key(KEYS["reset"])
    assert s.snapshot()[3] is True and s.snapshot()[3] is False  # reset is consumed once


def test_has_display() -> None:
    assert not has_display({})
    assert not has_display({"DISPLAY": ""})
    assert has_display({"DISPLAY": ":0"})
    assert has_display({"WAYLAND_DISPLAY": "wayland-0"})


def test_view_without_display_exits_2_with_one_line(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.delenv("DISPLAY", raising=False)
    monkeypatch.delenv("WAYLAND_DISPLAY", raising=False)
    buf = io.StringIO()
    assert viewer.view(WalkConfig(), stream=buf) == 2
    lines = buf.getvalue().splitlines()
    assert lines == [NO_DISPLAY_MESSAGE]
    assert "--video" in lines[0]


def _no_display_env() -> dict[str, str]:
    env = {k: v for k, v in os.environ.items() if k not in ("DISPLAY", "WAYLAND_DISPLAY")}
    env.setdefault("MUJOCO_GL", "egl")
    return env


def test_cli_view_without_display_exits_2_with_one_line() -> None:
    """Through the ``hlip`` command line (``hlip cassie view`` is registered by hlip.apps.cassie_cli)."""
    r = subprocess.run(
        [sys.executable, "-m", "hlip.cli", "cassie", "view"],
        env=_no_display_env(),
        capture_output=True,
        text=True,
        timeout=120,
        cwd=ROOT,
    )
    assert r.returncode == 2
    assert r.stdout == ""
    assert r.stderr.splitlines() == [NO_DISPLAY_MESSAGE]


_SCRIPT = """
from hlip.apps.viewer import view
from hlip.sim.walk import WalkConfig
rc = view(WalkConfig(sagittal="p1", coronal="p2", velocity=(0.1, 0.0)), duration_s=0.2, realtime=False)
print("VIEW_RC", rc, flush=True)
"""


@pytest.mark.skipif(shutil.which("xvfb-run") is None, reason="xvfb-run not installed (apt-get install xvfb)")
def test_viewer_runs_under_xvfb() -> None:
    """The passive viewer opens on a virtual X display, steps 0.2 s, closes, and the process exits
    cleanly (``view`` joins the viewer's render thread before returning)."""
    r = subprocess.run(
        ["xvfb-run", "-a", "-s", "-screen 0 800x600x24", sys.executable, "-c", _SCRIPT],
        env=_no_display_env(),
        capture_output=True,
        text=True,
        timeout=240,
        cwd=ROOT,
    )
    assert "VIEW_RC 0" in r.stdout, r.stderr[-2000:]
    assert "closed after 0.2" in r.stderr
    assert r.returncode == 0


# The viewer runs paced to the wall clock for 4 s so that the keys (sent over ~1.2 s, 1 s after the
# window appears) arrive before it closes, however fast the controller is (unpaced, a 1.5 s run ended
# before the last key once the tick got faster).
_KEYS_SCRIPT = """
set -e
"$PYTHON" -c '
from hlip.apps.viewer import view
from hlip.sim.walk import WalkConfig
print("VIEW_RC", view(WalkConfig(), duration_s=4.0, realtime=True), flush=True)
' &
pid=$!
for i in $(seq 1 240); do
  w=$(xdotool search --name MuJoCo 2>/dev/null | head -1) || true
  [ -n "$w" ] && break
  sleep 0.5
done
sleep 1
for k in Up Up Left bracketleft; do xdotool key --window "$w" "$k"; sleep 0.3; done
wait $pid
"""


@pytest.mark.skipif(
    shutil.which("xvfb-run") is None or shutil.which("xdotool") is None,
    reason="needs xvfb-run and xdotool (apt-get install xvfb xdotool)",
)
def test_viewer_keys_under_xvfb() -> None:
    """Real key events (xdotool) reach the viewer's key callback: Up, Up, Left, [ change the command."""
    r = subprocess.run(
        ["xvfb-run", "-a", "-s", "-screen 0 1024x768x24", "bash", "-c", _KEYS_SCRIPT],
        env={**_no_display_env(), "PYTHON": sys.executable},
        capture_output=True,
        text=True,
        timeout=300,
        cwd=ROOT,
    )
    assert "VIEW_RC 0" in r.stdout, r.stderr[-2000:]
    for line in (
        "sP2-cP2, command (+0.05, +0.00) m/s",
        "sP2-cP2, command (+0.10, +0.00) m/s",
        "sP2-cP2, command (+0.10, +0.05) m/s",
        "sP1-cP2, command (+0.10, +0.05) m/s",
    ):
        assert f"hlip cassie view: {line}" in r.stderr, r.stderr[-2000:]
