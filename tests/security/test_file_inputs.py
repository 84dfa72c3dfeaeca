"""File names in scenarios, goals and on the command line (issue 13 #12, #1 audit).

FIFOs block a reader forever and /dev/zero never ends: only regular files under a size bound are
read.  Every refusal is one line naming the file (status 2 at the CLI), never a traceback.
"""

from __future__ import annotations

import contextlib
import os
import subprocess
import sys
import textwrap
import threading
from collections.abc import Iterator
from pathlib import Path

import pytest
from typer.testing import CliRunner

from dexkin._files import MAX_YAML_FILE_BYTES, read_text_file
from dexkin.app import build_scenario
from dexkin.app.plan import GoalFileError, load_goal
from dexkin.cli import app
from dexkin.exceptions import DexkinError
from dexkin.io import ScenarioError, load_scenario, scenario_from_yaml

pytestmark = pytest.mark.skipif(not hasattr(os, "mkfifo"), reason="POSIX special files")

runner = CliRunner()
HAND = Path(__file__).resolve().parents[2] / "src" / "dexkin" / "data" / "hands"

BASE = """\
object:
  surface: {type: sphere, radius: 1.0}
fingers:
  - {name: left, type: free, surface: {type: sphere, radius: 0.2}}
  - {name: right, type: free, surface: {type: sphere, radius: 0.2}}
contacts:
  - {finger: left, model: pure_rolling, eta: {alpha_o: [0, 0], alpha_f: [0, 0], psi: 0}}
  - {finger: right, model: pure_rolling, eta: {alpha_o: [0, 2.0], alpha_f: [0, 0], psi: 0}}
"""

URDF_FINGER = """\
object:
  surface: {type: sphere, radius: 0.04}
  pose: {position: [0.0, 0.0, 0.2]}
fingers:
  - {name: f, type: urdf, urdf: "%s", base_link: palm, tip_link: tip, theta: [0.1]}
contacts:
  - {finger: f, model: point_with_friction, point: [0, 0, 0.1], normal: [0, 0, 1]}
"""


@contextlib.contextmanager
def unblocked(fifo: Path, after: float = 5.0) -> Iterator[None]:
    """If something still blocks opening ``fifo`` for reading after ``after`` seconds, open it
    for writing and close it, so that the reader sees an empty file instead of hanging the
    test run (the test then fails on the message instead)."""
    done = threading.Event()

    def writer() -> None:
        if not done.wait(after):
            os.close(os.open(fifo, os.O_WRONLY))

    t = threading.Thread(target=writer, daemon=True)
    t.start()
    try:
        yield
    finally:
        done.set()


def one_line(exc: BaseException, *fragments: str) -> str:
    msg = str(exc)
    assert "\n" not in msg, msg
    for f in fragments:
        assert f in msg, msg
    return msg


def test_a_fifo_scenario_is_refused_without_blocking(tmp_path: Path) -> None:
    fifo = tmp_path / "scenario.yaml"
    os.mkfifo(fifo)
    with unblocked(fifo), pytest.raises(ScenarioError) as info:
        load_scenario(fifo)
    one_line(info.value, str(fifo), "FIFO", "not a scenario file")


def test_a_character_device_is_refused(tmp_path: Path) -> None:
    with pytest.raises(ScenarioError) as info:
        load_scenario("/dev/null")
    one_line(info.value, "/dev/null", "character device")
    link = tmp_path / "link.yaml"
    link.symlink_to("/dev/null")
    with pytest.raises(ScenarioError) as info:
        load_scenario(link)
    one_line(info.value, "character device")


def test_a_directory_and_a_missing_file(tmp_path: Path) -> None:
    with pytest.raises(ScenarioError) as info:
        load_scenario(tmp_path)
    one_line(info.value, "is a directory")
    with pytest.raises(ScenarioError) as info:
        load_scenario(tmp_path / "nope.yaml")
    one_line(info.value, "scenario file not found")


def test_a_scenario_over_the_size_bound_is_refused_unread(tmp_path: Path) -> None:
    p = tmp_path / "big.yaml"
    with open(p, "wb") as fh:  # sparse: nothing written
        fh.truncate(MAX_YAML_FILE_BYTES + 1)
    with pytest.raises(ScenarioError) as info:
        load_scenario(p)
    one_line(info.value, "more than the 1 MiB allowed")


def test_a_file_at_the_bound_is_read(tmp_path: Path) -> None:
    p = tmp_path / "edge.yaml"
    body = BASE.encode()
    p.write_bytes(body + b"#" * (MAX_YAML_FILE_BYTES - len(body)))
    assert len(read_text_file(p, "scenario file", ScenarioError,
                              max_bytes=MAX_YAML_FILE_BYTES)) == MAX_YAML_FILE_BYTES


def test_line_ends_are_translated_as_read_text_does(tmp_path: Path) -> None:
    p = tmp_path / "crlf.yaml"
    p.write_bytes(b"a: 1\r\nb: 2\rc: 3\n")
    assert read_text_file(p, "f", ScenarioError) == p.read_text(encoding="utf-8")


def test_a_nul_byte_in_a_file_name(tmp_path: Path) -> None:
    with pytest.raises(ScenarioError) as info:
        load_scenario(str(tmp_path / "a\x00b.yaml"))
    one_line(info.value, "NUL byte")
    with pytest.raises(ScenarioError) as info:
        scenario_from_yaml(URDF_FINGER % "hand\\0.urdf", source="bad.yaml")
    one_line(info.value, "fingers[0].urdf", "control characters", "'\\x00'")


def test_a_fifo_as_urdf_is_refused_without_blocking(tmp_path: Path) -> None:
    pytest.importorskip("yourdfpy")
    fifo = tmp_path / "hand.urdf"
    os.mkfifo(fifo)
    scn = scenario_from_yaml(URDF_FINGER % "hand.urdf", base_dir=tmp_path)
    with unblocked(fifo), pytest.raises(ScenarioError) as info:
        build_scenario(scn)
    one_line(info.value, "fingers[0].urdf", "FIFO", "not a URDF file")


def test_a_fifo_goal_file_is_refused_without_blocking(tmp_path: Path) -> None:
    fifo = tmp_path / "goal.yaml"
    os.mkfifo(fifo)
    with unblocked(fifo), pytest.raises(GoalFileError) as info:
        load_goal(fifo)
    one_line(info.value, "FIFO", "not a goal file")
    with pytest.raises(GoalFileError) as info:
        load_goal("/dev/null")
    one_line(info.value, "character device")


def test_the_cli_refuses_a_fifo_with_one_line(tmp_path: Path) -> None:
    fifo = tmp_path / "s.yaml"
    os.mkfifo(fifo)
    with unblocked(fifo):
        r = runner.invoke(app, ["analyze", str(fifo)])
    assert r.exit_code == 2, r.output
    lines = r.stderr.splitlines()
    assert len(lines) == 1 and lines[0].startswith("error: ") and "FIFO" in lines[0]


def test_endless_devices_are_refused_in_a_bounded_child(tmp_path: Path) -> None:
    """/dev/zero and /dev/urandom (directly, by a symlink, as a URDF and at the CLI) in a child
    whose memory is capped at 2 GiB and time at 120 s: a reader that does not check them fails
    there instead of exhausting the machine."""
    for dev in ("/dev/zero", "/dev/urandom"):
        if not os.path.exists(dev):
            pytest.skip(f"no {dev}")
    (tmp_path / "zero.yaml").symlink_to("/dev/zero")
    (tmp_path / "s.yaml").write_text(URDF_FINGER % "/dev/urandom")
    script = textwrap.dedent("""
        import resource, sys
        from pathlib import Path
        resource.setrlimit(resource.RLIMIT_AS, (2 << 30, 2 << 30))
        from typer.testing import CliRunner
        from dexkin.cli import app
        from dexkin.exceptions import DexkinError
        from dexkin.app import build_scenario
        from dexkin.io import load_scenario
        from dexkin.app.plan import load_goal
        tmp = Path(sys.argv[1])
        calls = [lambda: load_scenario("/dev/zero"), lambda: load_scenario("/dev/urandom"),
                 lambda: load_scenario(tmp / "zero.yaml"), lambda: load_goal("/dev/zero")]
        try:
            import yourdfpy  # noqa: F401
            calls.append(lambda: build_scenario(load_scenario(tmp / "s.yaml")))
        except ImportError:
            pass
        for call in calls:
            try:
                call()
            except DexkinError as exc:
                assert "character device" in str(exc), exc
            else:
                raise SystemExit("accepted")
        r = CliRunner().invoke(app, ["analyze", "/dev/zero"])
        assert r.exit_code == 2 and "character device" in r.stderr, r.output
        print("all refused")
    """)
    r = subprocess.run([sys.executable, "-c", script, str(tmp_path)], capture_output=True,
                       text=True, timeout=120)
    assert r.returncode == 0 and "all refused" in r.stdout, r.stderr[-2000:]


@pytest.mark.parametrize(("old", "new", "where"), [
    ("radius: 1.0}", "radius: 1e308}", "object.surface.radius"),
    ("radius: 1.0}", "radius: 1.0e10}", "object.surface.radius"),
    ("{type: sphere, radius: 1.0}", "{type: ellipsoid, semi_axes: [1e308, 1, 1]}",
     "object.surface.semi_axes[0]"),
    ("alpha_o: [0, 0]", "alpha_o: [1e300, 0]", "contacts[0].eta.alpha_o[0]"),
    ("{type: sphere, radius: 1.0}", "{type: sphere, radius: 1.0}\n  pose: {position: "
     "[0, 0, -1e200]}", "object.pose.position[2]"),
])
def test_huge_magnitudes_are_refused_at_validation(old: str, new: str, where: str) -> None:
    """A radius of 1e308 gave an OverflowError traceback (status 1) inside the contact
    kinematics; every number of a scenario is now bounded by 1e9."""
    with pytest.raises(ScenarioError) as info:
        build_scenario(scenario_from_yaml(BASE.replace(old, new, 1), source="bad.yaml"))
    one_line(info.value, f"bad.yaml: {where}", "at most 1e+09")


def test_the_cli_reports_huge_magnitudes_with_status_2(tmp_path: Path) -> None:
    p = tmp_path / "big.yaml"
    p.write_text(BASE.replace("radius: 1.0}", "radius: 1e308}", 1))
    r = runner.invoke(app, ["analyze", str(p)])
    assert r.exit_code == 2 and r.stdout == ""
    lines = r.stderr.splitlines()
    assert len(lines) == 1 and lines[0].startswith("error: ") and "radius" in lines[0]


def test_read_text_file_raises_the_given_error(tmp_path: Path) -> None:
    class CustomError(DexkinError):
        pass

    with pytest.raises(CustomError, match="widget not found"):
        read_text_file(tmp_path / "nope", "widget", CustomError)
