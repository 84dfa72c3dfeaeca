"""The first-use line of the compiled kernel: said once, only when the cache lacks the kernel."""

from __future__ import annotations

import io
from pathlib import Path
from types import SimpleNamespace

import numpy as np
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


def _fixed_loop() -> object:
    """A fresh dispatcher of a fixed 6-step loop (one per call: Numba compiles each once)."""
    import numba

    @numba.njit
    def pair_products(a):  # type: ignore[no-untyped-def]
        s = 0.0
        for i in range(6):
            s += a[i] * a[5 - i]
        return s

    return pair_products


def _body(dispatcher: object) -> str:
    """The optimised LLVM IR of the compiled function's own definition."""
    import re

    ir = next(iter(dispatcher.inspect_llvm().values()))  # type: ignore[attr-defined]
    match = re.search(r"define [^\n]*pair_products[^\n]*\n(.*?)\n}", ir, re.S)
    assert match is not None
    return match.group(1)


def test_compile_options_turn_unrolling_off_and_keep_the_results() -> None:
    pytest.importorskip("numba")
    from llvmlite import binding as llvm

    a = 0.1 + 1.7 * np.arange(6.0) ** 1.5
    outside, inside = _fixed_loop(), _fixed_loop()
    expected = float(sum(a[i] * a[5 - i] for i in range(6)))  # the same order of additions
    assert outside(a) == expected  # type: ignore[operator]
    original = llvm.create_pass_builder
    with kernels.compile_options():
        assert llvm.create_pass_builder is not original
        assert inside(a) == expected  # type: ignore[operator]
    assert llvm.create_pass_builder is original
    # unrolled in full outside (no loop counter left), a loop inside
    assert " phi " not in _body(outside)
    assert " phi " in _body(inside)


def test_compile_options_restore_the_pass_builder_on_error() -> None:
    pytest.importorskip("numba")
    from llvmlite import binding as llvm

    original = llvm.create_pass_builder
    with pytest.raises(RuntimeError, match="inside"), kernels.compile_options():
        raise RuntimeError("inside")
    assert llvm.create_pass_builder is original
