"""Output files are written atomically (issue 13, item 10).

A write that fails midway (a full disk, a file-size limit, a writer error), a SIGTERM or a
SIGKILL during the write never leaves a partial file under the target name (nor, except after
SIGKILL, a temporary file), the command exits 2 with one `error:` line naming the target, and a
user's file is never replaced without --force.
"""

from __future__ import annotations

import errno
import json
import os
import resource
import signal
import subprocess
import sys
import textwrap
from pathlib import Path

import numpy as np
import pytest
from typer.testing import CliRunner

from dexkin.cli import EXIT_SCENARIO_ERROR, app
from dexkin.trajectory import Trajectory

ROOT = Path(__file__).resolve().parents[2]
PAPER = ROOT / "examples" / "paper_section3.yaml"
CCW = "0,-1,0,0,0,1"
runner = CliRunner()


def one_error_line(stderr: str, *fragments: str) -> str:
    lines = stderr.splitlines()
    assert len(lines) == 1, stderr
    assert lines[0].startswith("error: "), stderr
    for f in fragments:
        assert f in lines[0], (f, lines[0])
    assert ".tmp" not in lines[0] and "partial" not in lines[0], lines[0]
    return lines[0]


def simulate_args(out: Path, *extra: str, steps: int = 5) -> list[str]:
    return ["simulate", str(PAPER), "--object-twist", CCW, "--duration", "0.1", "--steps",
            str(steps), "--out", str(out), *extra]


def files(folder: Path) -> list[str]:
    return sorted(p.name for p in folder.iterdir())


# ---------------------------------------------------------------- the writer itself
def test_write_atomic_failing_midway_leaves_nothing(tmp_path: Path) -> None:
    from dexkin._output import OutputError, write_atomic

    def half(fh) -> None:
        fh.write(b"x" * 1000)
        raise OSError(errno.ENOSPC, "No space left on device", fh.name)

    target = tmp_path / "out.bin"
    with pytest.raises(OutputError, match=r"out\.bin: No space left on device") as info:
        write_atomic(target, half)
    assert ".tmp" not in str(info.value)
    assert files(tmp_path) == []
    # the same with a user's file in place and overwrite: the file keeps its content
    target.write_bytes(b"user data")
    with pytest.raises(OutputError):
        write_atomic(target, half, overwrite=True)
    assert files(tmp_path) == ["out.bin"] and target.read_bytes() == b"user data"


def test_write_atomic_refuses_a_file_that_appeared_meanwhile(tmp_path: Path) -> None:
    from dexkin._output import OutputError, write_atomic

    target = tmp_path / "out.txt"

    def racing(fh) -> None:
        fh.write(b"new")
        target.write_bytes(b"written by someone else")

    with pytest.raises(OutputError, match="exists; refusing to overwrite"):
        write_atomic(target, racing)
    assert target.read_bytes() == b"written by someone else"
    assert files(tmp_path) == ["out.txt"]
    write_atomic(target, "text", overwrite=True)
    assert target.read_text() == "text"
    assert (target.stat().st_mode & 0o777) == 0o666 & ~_umask()  # not mkstemp's 0600


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


def test_write_atomic_refuses_non_regular_targets(tmp_path: Path) -> None:
    from dexkin._output import OutputError, write_atomic

    (tmp_path / "dev").symlink_to("/dev/null")
    with pytest.raises(OutputError, match="not a regular file"):
        write_atomic(tmp_path / "dev", "x", overwrite=True)
    with pytest.raises(OutputError, match="is a directory"):
        write_atomic(tmp_path, "x", overwrite=True)
    with pytest.raises(OutputError, match="does not exist"):
        write_atomic(tmp_path / "no" / "x.txt", "x")
    assert files(tmp_path) == ["dev"]


# ---------------------------------------------------------------- the commands, in process
def test_simulate_npz_failing_midway(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    import numpy.lib.format as npformat

    real, count = npformat.write_array, [0]

    def fill_disk(fp, array, *args, **kwargs):
        count[0] += 1
        if count[0] == 3:
            raise OSError(errno.ENOSPC, "No space left on device")
        return real(fp, array, *args, **kwargs)

    monkeypatch.setattr(npformat, "write_array", fill_disk)
    out = tmp_path / "t.npz"
    r = runner.invoke(app, simulate_args(out))
    assert r.exit_code == EXIT_SCENARIO_ERROR, r.output
    one_error_line(r.stderr, str(out), "No space left on device")
    assert files(tmp_path) == []


def test_render_failing_midway(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    pytest.importorskip("matplotlib", reason="the viz extra is not installed")
    from PIL import Image

    traj = tmp_path / "t.npz"
    assert runner.invoke(app, simulate_args(traj, steps=2)).exit_code == 0

    def broken_save(self, fp, *args, **kwargs):
        Path(fp).write_bytes(b"GIF89a half")
        raise ValueError(f"encoder error writing {fp}")

    monkeypatch.setattr(Image.Image, "save", broken_save)
    gif = tmp_path / "roll.gif"
    r = runner.invoke(app, ["render", str(traj), "--out", str(gif), "--max-frames", "2"])
    assert r.exit_code == EXIT_SCENARIO_ERROR, r.output
    one_error_line(r.stderr, f"cannot write {gif}", "encoder error")
    assert files(tmp_path) == ["t.npz"]


def test_optimize_failing_at_fsync(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    import dexkin._output

    def no_sync(fd: int) -> None:
        raise OSError(errno.EIO, "Input/output error")

    monkeypatch.setattr(dexkin._output.os, "fsync", no_sync)
    out = tmp_path / "better.yaml"
    r = runner.invoke(app, ["optimize-grasp", str(PAPER), "--measure", "eps", "--steps", "1",
                            "--out", str(out)])
    assert r.exit_code == EXIT_SCENARIO_ERROR, r.output
    one_error_line(r.stderr, str(out), "Input/output error")
    assert files(tmp_path) == []


def test_permission_denied_is_a_one_line_error(tmp_path: Path,
                                               monkeypatch: pytest.MonkeyPatch) -> None:
    """A read-only folder (faked: the tests may run as root, who may write anywhere)."""
    import dexkin._output

    monkeypatch.setattr(dexkin._output.os, "access", lambda *a, **k: False)
    for args in (simulate_args(tmp_path / "t.npz"),
                 ["optimize-grasp", str(PAPER), "--measure", "eps", "--steps", "1", "--out",
                  str(tmp_path / "o.yaml")]):
        r = runner.invoke(app, args)
        assert r.exit_code == EXIT_SCENARIO_ERROR, r.output
        one_error_line(r.stderr, "permission denied", str(tmp_path))
    assert files(tmp_path) == []


def test_device_targets_are_refused_even_with_force(tmp_path: Path) -> None:
    link = tmp_path / "null.npz"
    link.symlink_to("/dev/null")
    r = runner.invoke(app, simulate_args(link, "--force"))
    assert r.exit_code == EXIT_SCENARIO_ERROR, r.output
    one_error_line(r.stderr, "not a regular file")
    assert files(tmp_path) == ["null.npz"] and link.is_symlink()


# ---------------------------------------------------------------- subprocesses
def _limited(limit: int):
    def apply() -> None:
        resource.setrlimit(resource.RLIMIT_FSIZE, (limit, limit))
    return apply


@pytest.mark.parametrize("args, name", [
    (["--format", "csv", "--steps", "5"], "t.csv"),  # 3.8 kB
    (["--format", "json", "--steps", "5"], "t.json"),  # 11 kB
    (["optimize-grasp"], "o.yaml"),
], ids=["csv", "json", "yaml"])
def test_file_size_limit_leaves_no_partial_file(tmp_path: Path, args: list[str],
                                                name: str) -> None:
    """`ulimit -f` (RLIMIT_FSIZE; Python ignores SIGXFSZ, so writes fail with EFBIG)."""
    out = tmp_path / name
    if args[0] == "optimize-grasp":
        cli = ["optimize-grasp", str(PAPER), "--measure", "eps", "--steps", "1", "--out",
               str(out)]
        limit = 512  # the improved scenario has 0.9 kB
    else:
        cli = ["simulate", str(PAPER), "--object-twist", CCW, "--duration", "0.1", "--out",
               str(out), *args]
        limit = 2048
    p = subprocess.run([sys.executable, "-m", "dexkin", *cli], capture_output=True, text=True,
                       timeout=120, preexec_fn=_limited(limit), cwd=tmp_path, check=False)
    assert p.returncode == EXIT_SCENARIO_ERROR, (p.stdout, p.stderr)
    one_error_line(p.stderr, str(out), "File too large")
    assert files(tmp_path) == []


_SLOW_WRITER = textwrap.dedent("""
    import sys, time
    import numpy.lib.format as npformat
    real, count = npformat.write_array, [0]
    def slow(*args, **kwargs):
        real(*args, **kwargs)
        count[0] += 1
        if count[0] == 3:  # some arrays written, the file is not complete
            print("MIDWRITE", flush=True)
            time.sleep(120)
    npformat.write_array = slow
    from dexkin.cli import main
    sys.argv = ["dexkin", *sys.argv[1:]]
    main()
""")


@pytest.mark.parametrize("sig, force", [(signal.SIGKILL, True), (signal.SIGTERM, False)],
                         ids=["SIGKILL-over-a-file", "SIGTERM"])
def test_killed_while_writing(tmp_path: Path, sig: signal.Signals, force: bool) -> None:
    out = tmp_path / "t.npz"
    if force:
        out.write_bytes(b"the user's previous file")
    cmd = [sys.executable, "-c", _SLOW_WRITER, *simulate_args(out, *(["--force"] * force))]
    with subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                          cwd=tmp_path) as p:
        assert p.stdout is not None
        line = p.stdout.readline()
        assert line.strip() == "MIDWRITE", (line, p.stderr.read() if p.stderr else "")
        p.send_signal(sig)
        p.wait(timeout=60)
    assert p.returncode != 0
    if force:  # SIGKILL cannot be caught: a temporary may stay, the target is intact
        assert out.read_bytes() == b"the user's previous file"
        assert all(n == "t.npz" or ".tmp" in n for n in files(tmp_path))
    else:  # SIGTERM is: nothing is left behind
        assert files(tmp_path) == []


def test_a_complete_write_loads(tmp_path: Path) -> None:
    out = tmp_path / "t.npz"
    r = runner.invoke(app, simulate_args(out, "--json"))
    assert r.exit_code == 0, r.output
    assert files(tmp_path) == ["t.npz"]
    tr = Trajectory.load(out)
    assert len(tr) == json.loads(r.stdout)["samples"]
    assert np.all(np.isfinite(tr.closure_residual))
