"""The kernel's layout (built in one place), its support rules, and its on-disk cache guard."""

from __future__ import annotations

import os
import time
from pathlib import Path

import numpy as np
import pytest

from dexkin.fast import CompiledGrasp
from dexkin.fast.kernels import _cache_dirs, _drop_stale_cache
from dexkin.fast.kernels import constants as kc
from dexkin.fast.kernels.arguments import KernelLayout
from dexkin.fast.pipeline import FastPipeline, kernel_layout
from dexkin.grasp import Grasp, SurfaceContact
from dexkin.lie import se3
from dexkin.surfaces import Ellipsoid, Sphere
from dexkin.surfaces.base import Derivatives
from helpers import six_joint_finger


class _OwnChartSphere(Sphere):
    """A Sphere subclass with its own derivatives (the kernel's formulas do not apply)."""

    def derivatives(self, alpha) -> Derivatives:  # type: ignore[no-untyped-def]
        return super().derivatives(alpha)


def _grasp(tip_b=None) -> Grasp:
    fingers = [six_joint_finger("a", -0.2), six_joint_finger("b", 0.2)]
    tip = se3.from_rotation_translation(np.eye(3), [0, 0, 0.02])
    contacts = [SurfaceContact("a", "pure_rolling", surface=Sphere(0.02), surface_pose=tip),
                SurfaceContact("b", "rolling", surface=tip_b or Sphere(0.03))]
    return Grasp(fingers, contacts, object_surface=Ellipsoid(0.12, 0.1, 0.08),
                 object_surface_pose=se3.exp(np.array([0.01, 0.0, -0.02, 0.1, 0.2, 0.0])))


def test_kernel_layout_fields() -> None:
    """Shapes and dtypes as documented; every array a writeable C-contiguous copy."""
    cg = CompiledGrasp(_grasp())
    lay = kernel_layout(cg.layout)
    assert isinstance(lay, KernelLayout)
    m, n = cg.m, cg.n
    for name, a in zip(KernelLayout._fields, lay, strict=True):
        assert a.flags.c_contiguous and a.flags.writeable, name
        assert a.dtype in (np.float64, np.int64), name
    assert lay.screws.shape[0::2] == (m, 6) and lay.coupling.shape[0::2] == (m, n)
    assert lay.Ad_os.shape == (6, 6)
    np.testing.assert_array_equal(lay.obj_chart, [kc.ELLIPSOID] * m)
    np.testing.assert_array_equal(lay.fin_par[:, 0], [0.02, 0.03])
    np.testing.assert_array_equal(lay.jgc_kind, [kc.PURE, kc.ROLL])
    np.testing.assert_array_equal(lay.dims, [2, 3])
    np.testing.assert_array_equal(lay.colofs, [6, 8])
    np.testing.assert_array_equal(lay.h_count, cg.wrench_dims)
    np.testing.assert_array_equal(lay.h_ofs, [0, cg.wrench_dims[0]])
    np.testing.assert_array_equal(lay.fcol0, [s.start for s in cg.finger_columns])
    np.testing.assert_array_equal(lay.fcol1, [s.stop for s in cg.finger_columns])


def test_surface_without_kernel_chart_runs_on_numpy() -> None:
    cg = CompiledGrasp(_grasp(tip_b=_OwnChartSphere(0.03)))
    assert kernel_layout(cg.layout).fin_chart[1] == -1
    pipe = FastPipeline(cg)
    assert pipe.backend == "numpy"
    if pipe._numba_unfit().startswith("a surface"):
        with pytest.raises(ValueError, match="the numba backend is not available: a surface"):
            FastPipeline(cg, "numba")


def test_cache_dirs_follow_numbas_naming(monkeypatch, tmp_path) -> None:
    """The NUMBA_CACHE_DIR location is Numba's own (its locator computes the same path)."""
    caching = pytest.importorskip("numba.core.caching")
    import dexkin.fast.kernels.qr as qr_module

    monkeypatch.setenv("NUMBA_CACHE_DIR", str(tmp_path))
    here = Path(os.path.abspath(os.path.dirname(qr_module.__file__)))
    sub = caching._CacheLocator.get_suitable_cache_subpath(qr_module.__file__)
    assert _cache_dirs(here) == [here / "__pycache__", tmp_path / sub]


def test_stale_cache_files_are_dropped(tmp_path) -> None:
    """Cache files older than the newest source go; newer ones and other files stay."""
    src = tmp_path / "kernels"
    cache = src / "__pycache__"
    cache.mkdir(parents=True)
    old = [cache / "driver.pipeline_batch-9.py311.nbi",
           cache / "driver.pipeline_batch-9.py311.1.nbc"]
    keep = [cache / "qr.house_cols-5.py311.nbi", cache / "qr.cpython-311.pyc"]
    for f in old + keep:
        f.write_bytes(b"x")
    t = time.time()
    for f in old:
        os.utime(f, (t - 100, t - 100))
    (src / "qr.py").write_text("# edited\n")
    os.utime(src / "qr.py", (t - 50, t - 50))
    os.utime(keep[1], (t - 100, t - 100))  # not a Numba file: left alone
    _drop_stale_cache(str(src))
    assert not any(f.exists() for f in old)
    assert all(f.exists() for f in keep)
    _drop_stale_cache(str(tmp_path / "missing"))  # no sources, no cache: nothing happens
