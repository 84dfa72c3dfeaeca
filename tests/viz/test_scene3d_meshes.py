"""URDF links with mesh collisions are drawn with their meshes (viz.scene3d).

The shipped three-finger hand with its fingertip pads' spheres replaced by an icosphere mesh of
the same radius (the hand of tests/fingers/test_urdf_mesh.py): its links' pictures, rendered
alone, cover the pixels of the sphere hand's links, the tip links included.
"""

from __future__ import annotations

import dataclasses
from pathlib import Path

import pytest

pytest.importorskip("yourdfpy", reason="URDF import needs yourdfpy: pip install 'dexkin[urdf]'")
trimesh = pytest.importorskip("trimesh", reason="meshes need trimesh: pip install 'dexkin[mesh]'")

from dexkin.app import build_scenario  # noqa: E402
from dexkin.io import load_scenario  # noqa: E402
from dexkin.viz.render3d import (  # noqa: E402
    Camera,
    _finger_local,
    _local,
    frames_from_state,
    render_images,
)
from dexkin.viz.scene3d import build_scene  # noqa: E402
from helpers import mesh_tip_scenario  # noqa: E402

ROOT = Path(__file__).parents[2]
R = 0.01


def _mesh_hand(tmp_path: Path):
    return build_scenario(load_scenario(mesh_tip_scenario(tmp_path, 3)))


def _links_only(built):
    fr = frames_from_state(built.grasp, built.state)
    sc = build_scene(built.grasp, object_points=_local(fr.object_pose, fr.contact_frames),
                     finger_points=_finger_local(fr))
    links = tuple(g for g in sc.geoms if g.carrier[0] == "urdf")
    return dataclasses.replace(sc, geoms=links), fr


def test_urdf_mesh_links_are_drawn_where_the_spheres_were(tmp_path: Path) -> None:
    mesh, fr_m = _links_only(_mesh_hand(tmp_path))
    sphere, fr_s = _links_only(build_scenario(load_scenario(
        ROOT / "examples/hand_three_finger_sphere.yaml")))
    tips = [g for g in mesh.geoms if 'type="mesh"' in g.shape]
    assert len(tips) == 3 and all(g.asset is not None for g in tips)
    assert [g.name for g in mesh.geoms] == [g.name for g in sphere.geoms]
    cam = Camera(elevation=60.0, azimuth=-60.0, distance=0.5, lookat=(0.0, 0.0, 0.05))
    seg_m = render_images(mesh, fr_m, width=160, height=120, camera=cam, segmentation=True)[0]
    seg_s = render_images(sphere, fr_s, width=160, height=120, camera=cam,
                          segmentation=True)[0]
    for j, g in enumerate(mesh.geoms):
        if g in tips:  # the icosphere covers the sphere's pixels
            a, b = seg_m == j, seg_s == j
            assert b.sum() > 10
            assert (a & b).sum() / (a | b).sum() > 0.8, g.name
    assert ((seg_m >= 0) == (seg_s >= 0)).mean() > 0.99
