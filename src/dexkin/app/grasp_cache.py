"""``dexkin grasp-cache``: N verified stable grasps of a scenario's hand and object, in one file.

For use as initial states elsewhere (a planner's starts, a learning environment's resets).
:func:`sample_grasps` draws candidates around the scenario's grasp and keeps the verified
ones; :func:`write_grasp_cache` writes them; :func:`load_grasp_cache` reads and validates a
file; :func:`grasp_cache_command` is what the command does.

**Candidates.**  Rounds of :data:`ROUND_SIZE` states: the scenario's joint angles perturbed by
Gaussians of standard deviation ``theta_sigma`` (:func:`dexkin.fast.sampling.sample_states`,
``vary=joints``; round r draws from the seed ``SeedSequence([seed, r])``), each projected onto
the position closure constraint (5) with the object pose held
(:func:`dexkin.fast.sampling.project_onto_closure`: the contacts are located again).  The
candidates are taken in order, so a cache of N grasps is the first N of a larger one with the
same seed.

**Kept** are the candidates that pass, in this order (the first failed test is counted):

1. closed: the largest per-contact closure residual is at most the scenario's closure
   tolerance (``tolerances.closure``);
2. every joint within its limits;
3. force closure: :func:`dexkin.stability.stability_batch` margin > ``FORCE_CLOSURE_TOL``
   (linearized cones, 8 edges), with the Ferrari–Canny ε₁ recorded;
4. no penetration: :func:`dexkin.planning.collision.clearance` — the contact-free links to the
   object (:attr:`~dexkin.planning.collision.Clearance.object_free`) and the fingers to each
   other at least ``−clearance_tol`` (default the closure tolerance).

**The file** (``.npz``, plain arrays, no pickles): ``object_pose`` ``(N, 4, 4)``, ``theta``
``(N, n)`` (the fingers' joints in scenario order), ``eta`` ``(N, m, 5)``, ``margin``,
``epsilon``, ``residual``, ``clearance`` ``(N,)`` (the smallest of the distances of test 4),
and ``metadata``, a JSON text: format and version, the scenario's path and SHA-256, the seed,
``theta_sigma``, the tolerances, the fingers (names, joints) and contacts, the counts tried,
passed (all tests; ``tried = passed + Σ rejected``), kept (the first N that passed) and
rejected by test, the dexkin version.
"""

from __future__ import annotations

import hashlib
import itertools
import json
import math
import zipfile
import zlib
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from dexkin._numerics import FORCE_CLOSURE_TOL
from dexkin._output import write_atomic
from dexkin._validation import as_float, as_int
from dexkin.exceptions import ArgumentError, DexkinError

__all__ = ["GRASP_CACHE_FORMAT", "GRASP_CACHE_VERSION", "MAX_COUNT", "ROUND_SIZE",
           "GraspCache", "GraspCacheOutcome", "grasp_cache_command", "load_grasp_cache",
           "sample_grasps", "write_grasp_cache"]

F = NDArray[np.float64]

#: ``metadata["format"]`` and ``metadata["version"]`` of a grasp-cache file.
GRASP_CACHE_FORMAT = "dexkin-grasp-cache"
GRASP_CACHE_VERSION = 1

#: Largest ``count`` (each grasp is a few hundred bytes; more is a typo).
MAX_COUNT = 100_000

#: The largest grasp-cache file read: its arrays uncompressed (10⁵ grasps of a 20-joint,
#: 5-contact hand take ~55 MB), checked before anything is decompressed.
MAX_CACHE_BYTES = 1024 * 1024 * 1024

#: The first bytes of a zip archive (an .npz file): a local file header or an empty archive.
_ZIP_MAGIC = (b"PK\x03\x04", b"PK\x05\x06")

#: Candidates per round.
ROUND_SIZE = 128

#: Default standard deviation (rad) of the joint-angle perturbations.
DEFAULT_THETA_SIGMA = 0.15

#: Default budget: at most this many candidates per grasp asked for (and at least one round).
TRIES_PER_GRASP = 50

#: Rejection reasons, in the order the tests run.
REJECTIONS = ("not_closed", "joint_limits", "not_force_closure", "penetration")

_ARRAYS = ("object_pose", "theta", "eta", "margin", "epsilon", "residual", "clearance")


@dataclass(frozen=True, eq=False)
class GraspCache:
    """N verified grasp states and their measures (module doc, **The file**).

    Attributes:
        object_pose: ``(N, 4, 4)`` g_po.
        theta: ``(N, n)`` joint angles, the fingers' in scenario order.
        eta: ``(N, m, 5)`` contact coordinates.
        margin: ``(N,)`` force-closure margins (> 0).
        epsilon: ``(N,)`` Ferrari–Canny ε₁.
        residual: ``(N,)`` largest per-contact closure residuals.
        clearance: ``(N,)`` smallest distance of the contact-free links to the object and of
            the fingers to each other.
        metadata: the JSON metadata (module doc).
    """

    object_pose: F
    theta: F
    eta: F
    margin: F
    epsilon: F
    residual: F
    clearance: F
    metadata: Mapping[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        for name in _ARRAYS:
            a = np.array(getattr(self, name), dtype=np.float64)
            a.flags.writeable = False
            object.__setattr__(self, name, a)

    def __len__(self) -> int:
        return int(self.theta.shape[0])

    def finger_configs(self, grasp: Any) -> tuple[F, ...]:
        """``theta`` split by finger: one ``(N, dof_f)`` array per finger of ``grasp``."""
        if sum(f.dof for f in grasp.fingers) != self.theta.shape[1]:
            raise ArgumentError(f"the cache has {self.theta.shape[1]} joint angles per grasp; "
                                f"the grasp's fingers have {sum(f.dof for f in grasp.fingers)}")
        return _split(self.theta, grasp)

    def states(self, grasp: Any) -> Any:
        """The N states as one batched :class:`~dexkin.grasp.GraspState` of ``grasp``."""
        from dexkin.grasp import GraspState

        return GraspState(self.object_pose, self.finger_configs(grasp), self.eta)


def _split(theta: F, grasp: Any) -> tuple[F, ...]:
    """``(B, n)`` joint angles as one ``(B, dof_f)`` array per finger."""
    cuts = np.cumsum([0] + [f.dof for f in grasp.fingers]).tolist()
    return tuple(theta[:, a:b] for a, b in itertools.pairwise(cuts))


def _round_seed(seed: int, r: int) -> int:
    return int(np.random.SeedSequence([seed, r]).generate_state(1)[0])


def sample_grasps(built: Any, count: int, *, seed: int = 0,
                  theta_sigma: float = DEFAULT_THETA_SIGMA, max_tries: int | None = None,
                  clearance_tol: float | None = None, scenario_path: str | Path | None = None,
                  progress: Callable[[str], None] | None = None) -> GraspCache:
    """``count`` verified stable grasps of a built scenario (module doc).

    Args:
        built: the :class:`~dexkin.app.BuiltScenario`.
        count: N, from 1 to :data:`MAX_COUNT`.
        seed: seed of the candidates (≥ 0).
        theta_sigma: standard deviation (rad, > 0) of the joint-angle perturbations.
        max_tries: most candidates tried (default ``TRIES_PER_GRASP · count``, at least one
            round).
        clearance_tol: allowed penetration (length, ≥ 0; default the closure tolerance).
        scenario_path: recorded in the metadata (with the file's SHA-256).
        progress: gets one line per round.

    Returns:
        The cache (its metadata holds the counts).

    Raises:
        ArgumentError: a bad argument, or fewer than ``count`` grasps found within
            ``max_tries`` (the message gives the counts by test).
        UnsupportedGraspError: a grasp the compiled sampling does not handle.
    """
    from dexkin.fast.compiled import CompiledGrasp
    from dexkin.fast.sampling import project_onto_closure, sample_states
    from dexkin.grasp import GraspState
    from dexkin.planning.collision import clearance, finger_capsules
    from dexkin.stability import stability_batch

    n_want = as_int(count, "count", minimum=1, maximum=MAX_COUNT, error=ArgumentError)
    seed = as_int(seed, "seed", minimum=0, maximum=2**63 - 1, error=ArgumentError)
    sigma = as_float(theta_sigma, "theta_sigma", positive=True, error=ArgumentError)
    budget = (max(TRIES_PER_GRASP * n_want, ROUND_SIZE) if max_tries is None else
              as_int(max_tries, "max_tries", minimum=1, error=ArgumentError))
    grasp = built.grasp
    closure_tol = float(built.scenario.tolerances.closure)
    ctol = closure_tol if clearance_tol is None else as_float(
        clearance_tol, "clearance_tol", nonnegative=True, error=ArgumentError)
    cg = CompiledGrasp(grasp)
    caps = finger_capsules(grasp)
    rejected = dict.fromkeys(REJECTIONS, 0)
    kept: list[dict[str, F]] = []
    tried, r = 0, 0
    while len(kept) < n_want and tried < budget:
        B = min(ROUND_SIZE, budget - tried)
        th, g, eta, _ = sample_states(cg, built.state, B, mode="random", vary=["joints"],
                                      sigma={"joints": sigma}, seed=_round_seed(seed, r))
        cl = project_onto_closure(grasp, th, g, eta, sampled=["joints"], tol=closure_tol,
                                  compiled=cg)
        ok = cl.closed.copy()
        rejected["not_closed"] += int(np.count_nonzero(~ok))
        c = np.flatnonzero(ok)
        configs = _split(cl.theta[c], grasp)
        lim = np.ones(c.size, dtype=bool)
        for fin, q in zip(grasp.fingers, configs, strict=True):
            lim &= fin.within_limits(q)
        rejected["joint_limits"] += int(np.count_nonzero(~lim))
        c, configs = c[lim], tuple(q[lim] for q in configs)
        if c.size:
            stab = stability_batch(grasp.kinematics(GraspState(cl.g_po[c], configs, cl.eta[c])))
            fc = np.asarray(stab.force_closure) & (np.asarray(stab.margin) > FORCE_CLOSURE_TOL)
            rejected["not_force_closure"] += int(np.count_nonzero(~fc))
            clr = clearance(grasp, cl.g_po[c], configs, fingers=caps).minimum(free=True)
            free = fc & (clr >= -ctol)
            rejected["penetration"] += int(np.count_nonzero(fc & ~free))
            for i in np.flatnonzero(free):
                kept.append({"object_pose": cl.g_po[c[i]], "theta": cl.theta[c[i]],
                             "eta": cl.eta[c[i]], "margin": stab.margin[i],
                             "epsilon": stab.epsilon_l1[i], "residual": cl.residual[c[i]],
                             "clearance": clr[i]})
        tried += B
        r += 1
        if progress is not None:
            progress(f"round {r}: {tried} candidates tried, {len(kept)} grasps kept")
    why = ", ".join(f"{v} {k.replace('_', ' ')}" for k, v in rejected.items())
    if len(kept) < n_want:
        raise ArgumentError(
            f"found {len(kept)} verified grasps in {tried} candidates ({why}), fewer than the "
            f"{n_want} asked for; ask for fewer, allow more tries or change theta_sigma")
    passed = len(kept)
    kept = kept[:n_want]
    meta: dict[str, Any] = {
        "format": GRASP_CACHE_FORMAT, "version": GRASP_CACHE_VERSION,
        "scenario": None if scenario_path is None else str(scenario_path),
        "scenario_sha256": (None if scenario_path is None else
                            hashlib.sha256(Path(scenario_path).read_bytes()).hexdigest()),
        "name": built.scenario.name, "seed": seed, "theta_sigma": sigma,
        "closure_tol": closure_tol, "clearance_tol": ctol,
        "force_closure_tol": FORCE_CLOSURE_TOL, "round_size": ROUND_SIZE,
        "fingers": [{"name": f.name, "dof": f.dof} for f in grasp.fingers],
        "contacts": grasp.m, "count": n_want, "tried": tried, "passed": passed, "kept": n_want,
        "rejected": rejected, "dexkin_version": _version(),
    }
    arrays = {k: np.array([row[k] for row in kept]) for k in _ARRAYS}
    return GraspCache(**arrays, metadata=meta)


def _version() -> str:
    from dexkin import __version__

    return __version__


def write_grasp_cache(cache: GraspCache, path: str | Path, *, overwrite: bool = False) -> Path:
    """Write the cache as ``.npz`` (module doc), atomically; never over a file unless ``overwrite``.

    Raises:
        OutputError: ``path`` exists without ``overwrite``, or cannot be written.
    """
    payload: dict[str, Any] = {k: np.asarray(getattr(cache, k)) for k in _ARRAYS}
    payload["metadata"] = np.array(json.dumps(dict(cache.metadata), sort_keys=True))

    def write(fh: Any) -> None:
        np.savez(fh, **payload)

    return write_atomic(path, write, overwrite=overwrite)


def load_grasp_cache(path: str | Path) -> GraspCache:
    """Read a grasp-cache file and check it: format, shapes, rigid poses, finite values.

    Raises:
        ArgumentError: not a grasp-cache file (naming the path and what is wrong).
    """
    from dexkin.lie import se3

    where = str(path)
    try:
        with open(path, "rb") as fh:  # ours to close, whatever np.load raises
            if fh.read(4) not in _ZIP_MAGIC:
                raise ValueError("it is not a zip archive")
            fh.seek(0)
            with zipfile.ZipFile(fh) as zf:  # sizes first: no zip bombs
                total = sum(info.file_size for info in zf.infolist())
            if total > MAX_CACHE_BYTES:
                raise ValueError(f"its arrays would expand to {total} bytes, more than the "
                                 f"{MAX_CACHE_BYTES} bytes dexkin reads")
            fh.seek(0)
            with np.load(fh, allow_pickle=False) as data:
                found = {k: np.asarray(data[k]) for k in data.files}
    except (OSError, ValueError, EOFError, zipfile.BadZipFile, zlib.error) as exc:
        raise ArgumentError(f"{where}: not a grasp-cache file (.npz of plain arrays): "
                            f"{' '.join(str(exc).split())[:200]}") from None
    missing = [k for k in (*_ARRAYS, "metadata") if k not in found]
    if missing:
        raise ArgumentError(f"{where}: not a grasp-cache file: missing arrays "
                            f"{', '.join(missing)}")
    try:
        meta = json.loads(str(found["metadata"][()]))
    except (ValueError, TypeError, IndexError, RecursionError):
        meta = None
    if not isinstance(meta, dict) or meta.get("format") != GRASP_CACHE_FORMAT:
        raise ArgumentError(f"{where}: not a grasp-cache file: its metadata is not a JSON "
                            f"object with format {GRASP_CACHE_FORMAT!r}")
    if meta.get("version") != GRASP_CACHE_VERSION:
        raise ArgumentError(f"{where}: grasp-cache version {meta.get('version')!r}; this dexkin "
                            f"reads version {GRASP_CACHE_VERSION}")
    arr: dict[str, F] = {}
    for k in _ARRAYS:
        a = found[k]
        if a.dtype.kind not in "fiu" or not np.all(np.isfinite(a)):
            raise ArgumentError(f"{where}: {k} must hold finite real numbers; got dtype "
                                f"{a.dtype}" + ("" if a.dtype.kind not in "fiu" else
                                                " with NaN or inf"))
        arr[k] = a.astype(np.float64)
    N = arr["theta"].shape[0] if arr["theta"].ndim == 2 else -1
    try:
        n = sum(int(f["dof"]) for f in meta["fingers"])
        m = int(meta["contacts"])
    except (KeyError, TypeError, ValueError):
        raise ArgumentError(f"{where}: metadata must give the fingers' dof and the number of "
                            "contacts") from None
    want = {"object_pose": (N, 4, 4), "theta": (N, n), "eta": (N, m, 5), "margin": (N,),
            "epsilon": (N,), "residual": (N,), "clearance": (N,)}
    for k, shape in want.items():
        if arr[k].shape != shape or N < 0:
            raise ArgumentError(f"{where}: {k} must have shape {shape} (N = {N} grasps, "
                                f"n = {n} joints, m = {m} contacts); got {arr[k].shape}")
    if meta.get("kept") != N:
        raise ArgumentError(f"{where}: the metadata counts {meta.get('kept')!r} grasps; the "
                            f"arrays hold {N}")
    try:
        se3.check_transform(arr["object_pose"], "object_pose")
    except DexkinError as exc:
        raise ArgumentError(f"{where}: {exc}") from None
    if np.any(arr["margin"] <= 0):
        raise ArgumentError(f"{where}: every margin must be > 0 (stable grasps); got "
                            f"{float(arr['margin'].min()):g}")
    return GraspCache(**arr, metadata=meta)


@dataclass(frozen=True)
class GraspCacheOutcome:
    """What ``dexkin grasp-cache`` prints: ``text`` (or the JSON of ``data``)."""

    data: dict[str, Any]
    text: str


def _stats(a: F) -> dict[str, float]:
    return {"min": float(np.min(a)), "median": float(np.median(a)), "max": float(np.max(a))}


def grasp_cache_command(scenario: str | Path, out: str | Path, *, count: int, seed: int = 0,
                        force: bool = False, as_json: bool = False,
                        theta_sigma: float = DEFAULT_THETA_SIGMA,
                        max_tries: int | None = None,
                        progress: Callable[[str], None] | None = None) -> GraspCacheOutcome:
    """Build the scenario, sample and verify ``count`` grasps, write ``out``, summarise.

    Raises:
        OutputError: ``out`` exists without ``force`` (checked before sampling).
        ScenarioError: a bad scenario.
        ArgumentError: a bad count, seed or σ, or too few grasps found.
    """
    from dexkin._output import check_output
    from dexkin.app.scenario import build_scenario
    from dexkin.io import load_scenario

    path = check_output(out, overwrite=force)
    built = build_scenario(load_scenario(scenario))
    cache = sample_grasps(built, count, seed=seed, theta_sigma=theta_sigma,
                          max_tries=max_tries, scenario_path=scenario, progress=progress)
    write_grasp_cache(cache, path, overwrite=force)
    meta = cache.metadata
    data = {"out": str(path), "count": len(cache), "tried": meta["tried"],
            "rejected": meta["rejected"], "seed": meta["seed"],
            "margin": _stats(cache.margin), "epsilon": _stats(cache.epsilon),
            "residual_max": float(cache.residual.max()),
            "clearance_min": float(cache.clearance.min())}
    rej = ", ".join(f"{v} {k.replace('_', ' ')}" for k, v in meta["rejected"].items())
    text = "\n".join([
        f"grasp cache: {len(cache)} verified stable grasps of {built.scenario.name!r} "
        f"written to {path}",
        f"tried       {meta['tried']} candidates (seed {meta['seed']}); rejected: {rej}",
        f"margin      min {_g(cache.margin.min())}  median {_g(np.median(cache.margin))}",
        f"epsilon     min {_g(cache.epsilon.min())}  median {_g(np.median(cache.epsilon))}",
        f"residual    max {_g(cache.residual.max())}",
        f"clearance   min {_g(cache.clearance.min())} (contact-free links, finger pairs)"])
    if as_json:
        text = json.dumps(data, indent=2)
    return GraspCacheOutcome(data, text)


def _g(x: float) -> str:
    return f"{float(x):.4g}" if math.isfinite(float(x)) else str(float(x))
