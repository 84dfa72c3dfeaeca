"""Shared fixtures: surface pairs, including non-orthogonal charts."""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np
import pytest

from dexkin.contact import ContactPair
from dexkin.surfaces import (
    Cylinder,
    Ellipsoid,
    ParametricSurface,
    Plane,
    Sphere,
    Spheroid,
    Torus,
)

# The compiled kernel's first-use line on stderr (tests/fast/test_first_use.py tests it) would
# otherwise appear in the stderr of whichever test first compiles the kernel, here and in the
# subprocesses tests start.
os.environ["DEXKIN_COMPILE_NOTICE"] = "0"
# MuJoCo picks its OpenGL backend when mujoco.gl_context is first imported: dexkin's renderer
# sets MUJOCO_GL=egl before importing mujoco, but in a test worker another test may have
# imported it first (a user who imports mujoco first sets MUJOCO_GL themselves: the renderer's
# error says so).  Headless test machines render through EGL.
if not os.environ.get("DISPLAY"):
    os.environ.setdefault("MUJOCO_GL", "egl")

#: Test files that run the compiled (Numba) kernels.  Under ``pytest -n N --dist loadgroup``
#: (the README's command) one worker runs them all, so the kernels compile once (~100 s of CPU
#: on a cold cache) instead of once in every worker at the same time.
NUMBA_TEST_FILES = frozenset({
    "tests/app/test_bench_sections.py", "tests/app/test_bench_simulate.py",
    "tests/app/test_bench_stability.py", "tests/app/test_numpy_baselines.py",
    "tests/cli/test_bench_sweep_cli.py", "tests/cli/test_finger_order_cli.py",
    "tests/cli/test_trust_cli.py", "tests/fast/kernels/test_charts.py",
    "tests/fast/kernels/test_layout.py", "tests/fast/kernels/test_linalg.py",
    "tests/fast/test_bench_sweep.py", "tests/fast/test_fast_pipeline.py",
    "tests/fast/test_first_use.py", "tests/fast/test_sweep_trust.py",
    "tests/stability/test_batched.py", "tests/test_hostile_inputs.py",
})
_ROOT = Path(__file__).resolve().parents[1]


#: The tests run once per shipped example.  In the default run they take only the examples of
#: :data:`DEFAULT_EXAMPLES` (each kind once: free fingertips, point contacts, a URDF hand, an MJCF
#: hand, a mesh, a plane, a 16-joint hand); the cases of every other example are marked slow, so
#: that the README's default command stays within its time (CI runs the slow ones too).
EVERY_EXAMPLE_TESTS = frozenset({
    "tests/cli/test_cli.py::test_text_report_of_every_example",
    "tests/cli/test_cli.py::test_json_of_every_example",
    "tests/cli/test_simulate.py::test_every_example_simulates",
    "tests/trajectory/test_simulate_batch.py::test_projected_joint_batches_equal_the_reference",
    "tests/trajectory/test_simulate_batch.py::test_object_mode_batches_equal_the_reference",
})
DEFAULT_EXAMPLES = frozenset({
    "paper_section3", "classic_point_contacts", "hand_three_finger_sphere",
    "hand_four_finger_ellipsoid", "hand_allegro_like_cylinder", "roll_egg_two_tips",
    "plan_flat_finger",
})
_missing = DEFAULT_EXAMPLES - {p.stem for p in (_ROOT / "examples").glob("*.yaml")}
assert not _missing, f"DEFAULT_EXAMPLES names no shipped example: {sorted(_missing)}"


@pytest.hookimpl(tryfirst=True)  # before -m 'not slow' deselects by marker
def pytest_collection_modifyitems(config: pytest.Config, items: list[pytest.Item]) -> None:
    for item in items:
        rel = Path(str(item.fspath)).resolve().relative_to(_ROOT).as_posix()
        if rel in NUMBA_TEST_FILES:
            item.add_marker(pytest.mark.xdist_group("numba"))
        callspec = getattr(item, "callspec", None)
        if callspec is not None and f"{rel}::{item.originalname}" in EVERY_EXAMPLE_TESTS:
            example = str(callspec.id).removesuffix(".yaml")
            if example not in DEFAULT_EXAMPLES:
                item.add_marker(pytest.mark.slow)


def sheared_cap() -> ParametricSurface:
    """A curved, non-orthogonal chart (M not diagonal), differentiated by complex step."""
    return ParametricSurface(
        lambda u, v: (u + 0.3 * v, v, -0.4 * u**2 - 0.1 * u * v - 0.3 * v**2),
        name="sheared_cap",
    )


def symbolic_bump() -> ParametricSurface:
    """A symbolic non-orthogonal chart: a cap of an elliptic paraboloid in skew coordinates."""
    return ParametricSurface.from_expressions(
        ["u - 0.2*v", "v + 0.1*u", "-0.5*u**2 - 0.35*v**2 + 0.05*u*v"], name="symbolic_bump")


#: (name, object surface, finger surface, a valid η) — the pairs that every contact test uses.
PAIRS = [
    ("sphere-plane", Sphere(1.0), Plane(), np.array([0.3, -0.4, 0.5, -0.2, 0.7])),
    ("plane-sphere", Plane(), Sphere(0.2), np.array([0.5, -0.2, 0.3, -0.4, 0.7])),
    ("sphere-sphere", Sphere(1.0), Sphere(0.2), np.array([0.2, 2.0, -0.3, 0.4, -1.1])),
    ("ellipsoid-torus", Ellipsoid(1.0, 0.8, 0.6), Torus(0.5, 0.2),
     np.array([0.3, 0.4, 0.2, -0.5, 0.7])),
    ("spheroid-cylinder", Spheroid(1.0, 0.6), Cylinder(0.3), np.array([0.5, 1.0, 0.4, 0.2, 2.1])),
    ("ellipsoid-sheared", Ellipsoid(1.2, 0.9, 0.7), sheared_cap(),
     np.array([-0.2, 0.6, 0.1, -0.15, 0.4])),
    ("symbolic-ellipsoid", symbolic_bump(), Ellipsoid(0.5, 0.4, 0.3),
     np.array([0.1, -0.2, 0.3, 2.5, -0.8])),
]


@pytest.fixture(params=PAIRS, ids=[p[0] for p in PAIRS])
def pair_eta(request: pytest.FixtureRequest) -> tuple[ContactPair, np.ndarray]:
    _, o, f, eta = request.param
    return ContactPair(o, f), eta
