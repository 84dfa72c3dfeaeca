"""matplotlib and Pillow are an optional extra: imported only when a picture is made."""

from __future__ import annotations

import subprocess
import sys

import pytest

from dexkin import DexkinError
from helpers import short_two_tip_roll


def test_importing_dexkin_viz_does_not_import_matplotlib_or_pillow() -> None:
    code = ("import dexkin, dexkin.viz, sys; "
            "print('matplotlib' in sys.modules, 'PIL' in sys.modules)")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True)
    assert out.stdout.split() == ["False", "False"]


@pytest.fixture
def small_trajectory():
    return short_two_tip_roll()


def test_a_picture_without_matplotlib_raises_a_one_line_dexkin_error(
        small_trajectory, monkeypatch, tmp_path) -> None:
    from dexkin.viz import (
        VizDependencyError,
        plot_grasp,
        plot_time_series,
        plot_traces,
        render_trajectory,
    )

    g, st, tr = small_trajectory
    monkeypatch.setitem(sys.modules, "matplotlib", None)  # `import matplotlib` now fails
    calls = [lambda: plot_time_series(tr), lambda: plot_traces(g, tr),
             lambda: plot_grasp(g, st), lambda: render_trajectory(tr, tmp_path / "a.gif")]
    for call in calls:
        with pytest.raises(VizDependencyError, match=r"pip install 'dexkin\[viz\]'") as info:
            call()
        assert isinstance(info.value, DexkinError) and isinstance(info.value, ImportError)
        assert "\n" not in str(info.value) and "matplotlib" in str(info.value)
    assert not (tmp_path / "a.gif").exists()


def test_a_gif_without_pillow_raises_a_one_line_dexkin_error(small_trajectory, monkeypatch,
                                                             tmp_path) -> None:
    pytest.importorskip("matplotlib")
    import matplotlib.backends.backend_agg  # noqa: F401  (matplotlib itself needs Pillow:
    import mpl_toolkits.mplot3d  # noqa: F401  load it first, then hide Pillow)

    from dexkin.viz import VizDependencyError, render_trajectory

    _, _, tr = small_trajectory
    monkeypatch.setitem(sys.modules, "PIL", None)
    with pytest.raises(VizDependencyError, match=r"GIF animations needs Pillow.*"
                                                 r"pip install 'dexkin\[viz\]'"):
        render_trajectory(tr, tmp_path / "a.gif")
    assert list(tmp_path.iterdir()) == []
