"""URDF files are parsed without entities, DTDs, network or XInclude (issue 13 #1 audit)."""

from __future__ import annotations

import os
import time
from pathlib import Path

import pytest

from dexkin.exceptions import UrdfError

pytest.importorskip("yourdfpy")

from dexkin._files import MAX_URDF_FILE_BYTES
from dexkin.fingers.urdf import UrdfModel, load_urdf

BODY = """<robot name="{name}">
  <link name="base"/>
  <link name="tip"><collision><geometry><sphere radius="0.01"/></geometry></collision></link>
  <joint name="j" type="revolute"><parent link="base"/><child link="tip"/>
    <axis xyz="0 0 1"/><limit lower="-1" upper="1"/></joint>
  {extra}
</robot>
"""


@pytest.fixture()
def secret(tmp_path: Path) -> Path:
    p = tmp_path / "secret.txt"
    p.write_text("TOPSECRET-7f3a")
    return p


def refused(tmp_path: Path, text: str, *fragments: str) -> str:
    p = tmp_path / "hostile.urdf"
    p.write_text(text)
    with pytest.raises(UrdfError) as info:
        load_urdf(p)
    msg = str(info.value)
    assert "\n" not in msg and "TOPSECRET" not in msg
    for f in fragments:
        assert f in msg, msg
    return msg


def test_a_plain_urdf_loads(tmp_path: Path) -> None:
    p = tmp_path / "ok.urdf"
    p.write_text(BODY.format(name="ok", extra=""))
    m = load_urdf(p)
    assert m.name == "ok" and m.joint_names == ("j",)


def test_internal_entities_are_not_expanded(tmp_path: Path) -> None:
    """The old parser expanded them: the robot name became 1,001 characters long."""
    dtd = ('<!DOCTYPE robot [<!ENTITY a "aaaaaaaaaa"><!ENTITY b "&a;&a;&a;&a;&a;&a;&a;&a;&a;'
           '&a;"><!ENTITY c "&b;&b;&b;&b;&b;&b;&b;&b;&b;&b;">]>\n')
    refused(tmp_path, dtd + BODY.format(name="r&c;", extra=""), "DOCTYPE")


def test_the_billion_laughs_is_refused_quickly(tmp_path: Path) -> None:
    ents = ['<!ENTITY l0 "lol">'] + [
        f'<!ENTITY l{k} "{("&l" + str(k - 1) + ";") * 10}">' for k in range(1, 10)]
    text = f"<!DOCTYPE robot [{''.join(ents)}]>\n" + BODY.format(name="&l9;", extra="")
    t0 = time.process_time()
    refused(tmp_path, text)
    assert time.process_time() - t0 < 5.0


def test_external_entities_do_not_read_local_files(tmp_path: Path, secret: Path) -> None:
    dtd = f'<!DOCTYPE robot [<!ENTITY x SYSTEM "file://{secret}">]>\n'
    refused(tmp_path, dtd + BODY.format(name="r&x;", extra=""))
    dtd = f'<!DOCTYPE robot [<!ENTITY % p SYSTEM "file://{secret}"> %p;]>\n'
    refused(tmp_path, dtd + BODY.format(name="r", extra=""))


def test_external_dtds_are_not_fetched(tmp_path: Path) -> None:
    """No network: a DTD on a closed local port would be an error or a hang, not a model."""
    dtd = '<!DOCTYPE robot SYSTEM "http://127.0.0.1:9/robot.dtd">\n'
    refused(tmp_path, dtd + BODY.format(name="r", extra=""), "DOCTYPE")


def test_xinclude_is_not_processed(tmp_path: Path, secret: Path) -> None:
    inc = (f'<xi:include xmlns:xi="http://www.w3.org/2001/XInclude" href="{secret}" '
           'parse="text"/>')
    p = tmp_path / "inc.urdf"
    p.write_text(BODY.format(name="r", extra=inc))
    try:
        m = load_urdf(p)
    except UrdfError as exc:
        assert "TOPSECRET" not in str(exc)
    else:
        assert "TOPSECRET" not in m.xml and m.name == "r"


def test_mesh_file_names_are_not_opened(tmp_path: Path) -> None:
    """Collision meshes are not loaded (only primitives give surfaces): a mesh naming a FIFO
    or /dev/zero does not block or read."""
    fifo = tmp_path / "mesh.stl"
    os.mkfifo(fifo)
    col = (f'<link name="m"><collision><geometry><mesh filename="{fifo}"/></geometry>'
           '</collision></link><joint name="jm" type="fixed"><parent link="tip"/>'
           '<child link="m"/></joint>')
    p = tmp_path / "mesh.urdf"
    p.write_text(BODY.format(name="r", extra=col))
    m = load_urdf(p)
    assert m.collisions("m")[0].kind == "mesh"


def test_a_urdf_over_the_size_bound_is_refused_unread(tmp_path: Path) -> None:
    p = tmp_path / "huge.urdf"
    with open(p, "wb") as fh:  # a sparse file: no 16 MiB written
        fh.truncate(MAX_URDF_FILE_BYTES + 1)
    with pytest.raises(UrdfError, match="more than the 16 MiB allowed"):
        load_urdf(p)
    with pytest.raises(UrdfError, match="more than the"):
        UrdfModel.from_string(" " * (MAX_URDF_FILE_BYTES + 1))


def test_processing_instructions_are_dropped(tmp_path: Path) -> None:
    p = tmp_path / "pi.urdf"
    p.write_text('<?xml-stylesheet href="http://127.0.0.1:9/s.xsl"?>\n'
                 + BODY.format(name="r", extra="<?evil payload?>"))
    m = load_urdf(p)
    assert "evil" not in m.xml and "xml-stylesheet" not in m.xml
