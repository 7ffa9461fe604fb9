"""Output paths are checked before any work (exit 2, one line), outputs are written whole or not at
all, out-of-range durations and pulses exit 2, and a closed stdout pipe ends quietly."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

from hlip.cli import EXIT_BROKEN_PIPE, main
from hlip.cli_outputs import atomic_output, atomic_outputs, check_output_dir, check_output_file
from hlip.errors import InvalidParameter

UNWRITABLE = "/proc/nope/x"  # /proc accepts no new files, even for root


def _run(capsys: pytest.CaptureFixture[str], *argv: str) -> tuple[int, str, str]:
    try:
        code = main(list(argv))
    except SystemExit as exc:  # argparse errors
        code = int(exc.code or 0)
    out, err = capsys.readouterr()
    return code, out, err


def _one_error_line(err: str, *needles: str) -> None:
    lines = err.strip().splitlines()
    assert len(lines) == 1, err
    assert lines[0].startswith("hlip: error: "), err
    assert "Traceback" not in err
    for n in needles:
        assert n in lines[0], (n, err)


def test_check_output_file_accepts_new_folders_without_creating_them(tmp_path: Path) -> None:
    target = tmp_path / "a" / "b" / "run.png"
    assert check_output_file(str(target), "--plot") == target
    assert not (tmp_path / "a").exists()  # only probed, nothing left behind
    assert list(tmp_path.iterdir()) == []


def test_check_output_file_rejects_folders_and_unwritable_places(tmp_path: Path) -> None:
    with pytest.raises(InvalidParameter, match="not an existing folder"):
        check_output_file(str(tmp_path), "--video")
    with pytest.raises(InvalidParameter, match=r"--video = '/proc/nope/x.mp4'"):
        check_output_file(UNWRITABLE + ".mp4", "--video")
    f = tmp_path / "file"
    f.write_text("x")
    with pytest.raises(InvalidParameter, match="is a file"):
        check_output_file(str(f / "below.png"), "--plot")
    with pytest.raises(InvalidParameter, match="not an existing file"):
        check_output_dir(str(f), "--out")
    assert check_output_dir(str(tmp_path / "new"), "--out") == tmp_path / "new"


def test_atomic_output_leaves_the_old_file_on_failure(tmp_path: Path) -> None:
    target = tmp_path / "out.json"
    target.write_text("old")
    with pytest.raises(KeyboardInterrupt), atomic_output(target) as tmp:
        tmp.write_text("half")
        raise KeyboardInterrupt
    assert target.read_text() == "old"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out.json"]
    with atomic_outputs([target, tmp_path / "sub" / "b.json"]) as (t1, t2):
        assert t1.suffix == ".json" and t1.parent == tmp_path
        t1.write_text("new")
        t2.write_text("b")
    assert target.read_text() == "new" and (tmp_path / "sub" / "b.json").read_text() == "b"


@pytest.mark.parametrize("option", ["--log", "--plot", "--video"])
def test_cassie_walk_checks_outputs_before_simulating(
    capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch, option: str
) -> None:
    import hlip.apps.cassie_cli as walk

    def no_run(*args: object, **kwargs: object) -> None:
        raise AssertionError("simulated before checking the output path")

    monkeypatch.setattr(walk, "run_walk", no_run)
    code, out, err = _run(capsys, "cassie", "walk", option, UNWRITABLE)
    assert code == 2 and out == ""
    _one_error_line(err, option, "/proc/nope/x")


def test_figures_out_must_be_a_folder(capsys: pytest.CaptureFixture[str], tmp_path: Path) -> None:
    f = tmp_path / "README.md"
    f.write_text("keep me")
    code, _, err = _run(capsys, "figures", "--out", str(f))
    assert code == 2
    _one_error_line(err, "--out", "README.md", "folder")
    assert f.read_text() == "keep me"


def test_aslip_optimize_checks_out_before_optimizing(
    capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch
) -> None:
    import hlip.aslip.walking as walking

    monkeypatch.setattr(walking, "get_gait", lambda *a, **k: (_ for _ in ()).throw(AssertionError("ran")))
    code, out, err = _run(capsys, "aslip", "optimize", "--out", "/proc/nope/gait.json")
    assert code == 2 and "saved to" not in out
    _one_error_line(err, "--out", "/proc/nope/gait.json")


def test_a_failed_save_exits_nonzero(monkeypatch: pytest.MonkeyPatch, tmp_path: Path) -> None:
    from hlip.aslip.trajopt import Gait
    from hlip.aslip.walking import get_gait

    def fail(self: Gait, path: object = None) -> Path:
        raise PermissionError(13, "Permission denied", str(path))

    monkeypatch.setattr(Gait, "save", fail)
    with pytest.raises(PermissionError):
        get_gait(path=tmp_path / "g.json", reoptimize=True, must_save=True)


@pytest.mark.parametrize(
    ("argv", "needle"),
    [
        (("cassie", "walk", "--duration", "1e9"), "(0, 600] s"),
        (("cassie", "walk", "--duration", "0"), "(0, 600] s"),
        (("cassie", "walk", "--command-time", "1e9"), "[0, 600] s"),
        (("cassie", "push", "--pulse", "1e9"), "(0, 10] s"),
        (("cassie", "push", "--observe", "inf"), "(0, 600] s"),
        (("cassie", "push", "--push-time", "500", "--observe", "200"), "<= 600 s"),
        (("aslip", "walk", "--velocity", "0.5", "--duration", "1e9"), "(0, 600] s"),
    ],
)
def test_huge_durations_exit_2_in_one_line(
    capsys: pytest.CaptureFixture[str], argv: tuple[str, ...], needle: str
) -> None:
    code, out, err = _run(capsys, *argv)
    assert code == 2 and out == ""
    _one_error_line(err, needle)


def test_closed_stdout_pipe_ends_quietly() -> None:
    """``hlip stabilize ... --json | head -c 1``: no BrokenPipeError traceback, exit 141."""
    argv = ["stabilize", "p1", "--x0", "0", "--v0", "0", "--steps", "20000", "--json"]
    proc = subprocess.Popen(
        [sys.executable, "-m", "hlip.cli", *argv], stdout=subprocess.PIPE, stderr=subprocess.PIPE
    )
    assert proc.stdout is not None and proc.stderr is not None
    assert proc.stdout.read(1) == b"{"
    proc.stdout.close()  # the reader goes away, as `head` does
    err = proc.stderr.read().decode()
    assert proc.wait(timeout=60) == EXIT_BROKEN_PIPE, err
    assert err == ""


def test_figure_files_are_complete_or_absent(tmp_path: Path) -> None:
    """A figure's PNG and CSV appear only once written whole: an exception while writing the CSV
    rows leaves neither the CSV nor a temporary file behind."""
    from matplotlib.figure import Figure

    from hlip.experiments.output import save_png, write_csv

    fig = Figure()
    fig.add_subplot().plot([0, 1], [0, 1])
    png = save_png(fig, tmp_path, "f", quick=True)
    assert png.is_file() and png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"

    def rows():
        yield (1.0, 2.0)
        raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        write_csv(tmp_path, "d", ("a", "b"), rows())
    assert sorted(p.name for p in tmp_path.iterdir()) == ["f.png"]
    path = write_csv(tmp_path, "d", ("a", "b"), [(1.0, 2.0)])
    assert path.read_text().splitlines() == ["a,b", "1,2"]
