"""The first-use line of the compiled kernel: said once, only when the cache lacks the kernel."""

from __future__ import annotations

import io
from pathlib import Path
from types import SimpleNamespace

import pytest

import dexkin.fast.kernels as kernels


def _dispatcher(cache_path: Path | None, signatures: list[object] | None = None) -> object:
    def pipeline_batch_flat() -> None: ...

    pipeline_batch_flat.__qualname__ = "pipeline_batch_flat"
    pipeline_batch_flat.__module__ = "dexkin.fast.kernels.driver"
    cache = None if cache_path is None else SimpleNamespace(cache_path=str(cache_path))
    return SimpleNamespace(signatures=signatures or [], _cache=cache, py_func=pipeline_batch_flat)


@pytest.fixture
def fresh(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(kernels, "_announced", False)
    monkeypatch.delenv("DEXKIN_COMPILE_NOTICE", raising=False)


def test_said_once_when_nothing_is_cached(tmp_path: Path, fresh: None) -> None:
    out = io.StringIO()
    assert kernels.announce_first_compile(_dispatcher(tmp_path), out)
    line = out.getvalue()
    assert line.count("\n") == 1
    assert line.startswith("dexkin: compiling the fast kernel once, about "
                           f"{kernels.FIRST_COMPILE_CPU_S} s of CPU")
    assert str(tmp_path) in line
    assert not kernels.announce_first_compile(_dispatcher(tmp_path), out)  # once per process
    assert out.getvalue() == line


def test_silent_when_the_cache_has_the_kernel(tmp_path: Path, fresh: None) -> None:
    (tmp_path / "driver.pipeline_batch_flat-494.py311.nbi").write_bytes(b"")
    out = io.StringIO()
    assert not kernels.announce_first_compile(_dispatcher(tmp_path), out)
    assert out.getvalue() == ""


def test_silent_when_the_environment_asks(tmp_path: Path, fresh: None,
                                         monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv("DEXKIN_COMPILE_NOTICE", "0")
    out = io.StringIO()
    assert not kernels.announce_first_compile(_dispatcher(tmp_path), out)
    assert out.getvalue() == ""


def test_silent_when_already_compiled_in_this_process(tmp_path: Path, fresh: None) -> None:
    out = io.StringIO()
    assert not kernels.announce_first_compile(_dispatcher(tmp_path, ["sig"]), out)
    assert out.getvalue() == ""


def test_the_real_dispatcher_exposes_what_the_check_reads() -> None:
    pytest.importorskip("numba")
    from dexkin.fast.kernels.driver import pipeline_batch_flat

    assert isinstance(pipeline_batch_flat._cache.cache_path, str)
    assert pipeline_batch_flat.py_func.__qualname__ == "pipeline_batch_flat"
    assert pipeline_batch_flat.py_func.__module__ == "dexkin.fast.kernels.driver"
    assert hasattr(pipeline_batch_flat, "signatures")
