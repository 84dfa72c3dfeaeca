"""app.grasp_cache: sampled grasps verified independently, the file's round trip, bad files."""

from __future__ import annotations

import json

import numpy as np
import pytest

from dexkin._numerics import FORCE_CLOSURE_TOL
from dexkin._output import OutputError
from dexkin.app.grasp_cache import (
    MAX_COUNT,
    load_grasp_cache,
    sample_grasps,
    write_grasp_cache,
)
from dexkin.exceptions import ArgumentError

SCENARIO = "examples/hand_three_finger_sphere.yaml"


@pytest.fixture(scope="module")
def built():
    from dexkin.app import build_scenario
    from dexkin.io import load_scenario

    return build_scenario(load_scenario(SCENARIO))


@pytest.fixture(scope="module")
def cache(built):
    return sample_grasps(built, 6, seed=3, scenario_path=SCENARIO)


def test_every_grasp_verified_by_the_reference_path(built, cache) -> None:
    from dexkin.grasp import GraspState
    from dexkin.planning.collision import clearance
    from dexkin.stability import ferrari_canny, force_closure

    grasp = built.grasp
    tol = float(built.scenario.tolerances.closure)
    assert len(cache) == 6
    configs = cache.finger_configs(grasp)
    for i in range(len(cache)):
        st = GraspState(cache.object_pose[i], tuple(c[i] for c in configs), cache.eta[i])
        res = np.max(grasp.closure_residual(st))
        assert res <= tol and res == pytest.approx(cache.residual[i], abs=1e-12)
        for fin, q in zip(grasp.fingers, st.finger_configs, strict=True):
            assert fin.within_limits(q)
        kin = grasp.kinematics(st)
        fc = force_closure(kin)
        assert bool(fc.force_closure) and float(fc.margin) > FORCE_CLOSURE_TOL
        assert cache.margin[i] == pytest.approx(float(fc.margin), abs=1e-9)
        assert cache.epsilon[i] == pytest.approx(float(ferrari_canny(kin).epsilon), abs=1e-9)
        cl = clearance(grasp, st.object_pose, st.finger_configs)
        assert cache.clearance[i] == pytest.approx(
            min(cl.object_free.min(), cl.fingers.min()), abs=1e-12)
        assert cache.clearance[i] >= -tol
    # the grasps differ from each other and from the scenario's
    assert np.min(np.ptp(cache.theta, axis=0)) > 1e-3
    # the object is held where the scenario puts it (only the joints are sampled)
    assert np.allclose(cache.object_pose, built.state.object_pose)


def test_counts_and_metadata(cache) -> None:
    meta = cache.metadata
    assert meta["tried"] == meta["passed"] + sum(meta["rejected"].values())
    assert meta["kept"] == meta["count"] == 6 <= meta["passed"]
    assert meta["scenario"] == SCENARIO and len(meta["scenario_sha256"]) == 64
    assert [f["name"] for f in meta["fingers"]] == ["f1", "f2", "f3"]


def test_same_seed_gives_a_prefix_other_seed_differs(built, cache) -> None:
    small = sample_grasps(built, 2, seed=3)
    assert np.array_equal(small.theta, cache.theta[:2])
    other = sample_grasps(built, 2, seed=4)
    assert not np.allclose(other.theta, cache.theta[:2])


def test_round_trip_and_no_overwrite(cache, tmp_path) -> None:
    path = tmp_path / "grasps.npz"
    write_grasp_cache(cache, path)
    back = load_grasp_cache(path)
    for k in ("object_pose", "theta", "eta", "margin", "epsilon", "residual", "clearance"):
        assert np.array_equal(getattr(back, k), getattr(cache, k))
    assert dict(back.metadata) == json.loads(json.dumps(dict(cache.metadata)))
    with pytest.raises(OutputError, match="exists"):
        write_grasp_cache(cache, path)
    write_grasp_cache(cache, path, overwrite=True)
    with np.load(path, allow_pickle=False) as data:  # plain arrays: no pickle needed
        assert data["theta"].shape == (6, 9)


def test_impossible_counts(built) -> None:
    with pytest.raises(ArgumentError, match="count must be a positive integer"):
        sample_grasps(built, 0)
    with pytest.raises(ArgumentError, match=f"≤ {MAX_COUNT}"):
        sample_grasps(built, MAX_COUNT + 1)
    with pytest.raises(ArgumentError, match="theta_sigma"):
        sample_grasps(built, 1, theta_sigma=-1.0)
    with pytest.raises(ArgumentError, match=r"found \d+ verified grasps in 3 candidates .*fewer "
                                            r"than the 5 asked for"):
        sample_grasps(built, 5, max_tries=3)


def _save(path, **arrays) -> None:
    with open(path, "wb") as fh:
        np.savez(fh, **arrays)


def _arrays(cache) -> dict:
    out = {k: np.array(getattr(cache, k)) for k in
           ("object_pose", "theta", "eta", "margin", "epsilon", "residual", "clearance")}
    out["metadata"] = np.array(json.dumps(dict(cache.metadata)))
    return out


def test_bad_files_are_refused(cache, tmp_path) -> None:
    p = tmp_path / "bad.npz"
    p.write_text("not a zip")
    with pytest.raises(ArgumentError, match="not a grasp-cache file"):
        load_grasp_cache(p)
    with pytest.raises(ArgumentError, match="not a grasp-cache file"):
        load_grasp_cache(tmp_path / "missing.npz")
    good = _arrays(cache)
    cases = {
        "missing arrays eta": {k: v for k, v in good.items() if k != "eta"},
        "format 'dexkin-grasp-cache'": good | {"metadata": np.array("[1, 2]")},
        "version 7": good | {"metadata": np.array(json.dumps(dict(cache.metadata)
                                                             | {"version": 7}))},
        r"theta must have shape \(6, 9\)": good | {"theta": good["theta"][:, :8]},
        r"eta must have shape \(6, 3, 5\)": good | {"eta": good["eta"][:5]},
        "with NaN or inf": good | {"margin": np.full(6, np.nan)},
        "counts 5 grasps": good | {"metadata": np.array(json.dumps(dict(cache.metadata)
                                                                   | {"kept": 5}))},
        "every margin must be > 0": good | {"margin": -good["margin"]},
        "rotation": good | {"object_pose": good["object_pose"] * 2},
    }
    for message, arrays in cases.items():
        _save(p, **arrays)
        with pytest.raises(ArgumentError, match=message):
            load_grasp_cache(p)
    # arrays that would expand beyond the bound are refused before decompressing
    from dexkin.app import grasp_cache as module

    with open(p, "wb") as fh:
        np.savez_compressed(fh, **(good | {"theta": np.zeros((6, 100_000))}))
    assert p.stat().st_size < 100_000
    with pytest.MonkeyPatch.context() as mp:
        mp.setattr(module, "MAX_CACHE_BYTES", 1_000_000)
        with pytest.raises(ArgumentError, match=r"would expand to .* more than the 1000000"):
            load_grasp_cache(p)
    # an object array needs pickle: refused, not unpickled
    _save(p, **(good | {"theta": np.array([object()] * 6, dtype=object)}))
    with pytest.raises(ArgumentError, match="not a grasp-cache file"):
        load_grasp_cache(p)
