"""Plans as sequences of phases: rolling or sliding with the current contacts, and gait steps.

A :class:`PhasedPlan` is a list of :class:`Phase` records in time order, each with its own
samples (:class:`PhaseSamples`).  Phase kinds (:data:`PHASE_KINDS`):

* ``"roll"`` / ``"slide"``: the object moves with the current contacts (today's planners,
  :func:`roll_phase` wraps their :class:`~dexkin.trajectory.Trajectory`); no finger is named;
* ``"lift"``: one finger breaks its contact and retreats from the object;
* ``"move"``: that finger moves through free space;
* ``"place"``: that finger approaches the object and makes a new contact (at its last sample).

Rules checked at construction (a plan that breaks one is refused with a
:class:`~dexkin.exceptions.PlanningError` naming the phase):

* times are contiguous: ``phases[i].t_end == phases[i + 1].t_start`` exactly, and each phase's
  samples run strictly increasing from its ``t_start`` to its ``t_end``;
* a ``lift`` of finger F is followed by ``move`` phases of F (any number) and then a ``place``
  of F; ``move`` and ``place`` appear only so; a plan does not end with a finger lifted;
* a finger lifted has no active contact until placed: its contacts are inactive in every
  sample of its ``lift`` and ``move`` phases and of its ``place`` phase but the last, where
  they are active again;
* η rows of inactive contacts are NaN, of active ones finite.

Samples keep the arrays of today's trajectory files that a phase needs: times ``t (S,)``,
object poses ``object_pose (S, 4, 4)`` (g_po), joint angles ``theta (S, n)`` (chain fingers in
finger order), contact coordinates ``eta (S, m, 5)``, the charts they are in
``chart (S, m, 2)`` and the active-contact mask ``active (S, m)``.

Files (:meth:`PhasedPlan.save`, :meth:`PhasedPlan.load`): one ``.npz`` of plain arrays, read
with ``np.load(allow_pickle=False)``: the samples of all phases concatenated (``t``, ``theta``,
``object_pose``, ``eta``, ``active``, ``chart``, ``sample_phase (N,)`` the phase of each
sample), the phases (``phase_kind (P,)`` int8 codes into ``phase_kind_names``,
``phase_finger (P,)`` (``""`` for none), ``phase_t0``, ``phase_t1``), the grasp's
``finger_names`` and ``contact_finger`` (the finger of each contact), and ``meta``, JSON text
(format name, version, metadata).
"""

from __future__ import annotations

import json
import os
import zipfile
import zlib
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Literal

import numpy as np
from numpy.typing import NDArray

from dexkin._output import atomic_output
from dexkin.exceptions import PlanningError

__all__ = [
    "PHASED_PLAN_FORMAT",
    "PHASE_KINDS",
    "Phase",
    "PhaseKind",
    "PhaseSamples",
    "PhasedPlan",
    "roll_phase",
]

F = NDArray[np.float64]
B = NDArray[np.bool_]

#: A phase kind (module docstring).
PhaseKind = Literal["roll", "slide", "lift", "move", "place"]

#: The phase kinds, in the order of their integer codes in files.
PHASE_KINDS: tuple[PhaseKind, ...] = ("roll", "slide", "lift", "move", "place")

#: The ``format`` entry of a phased plan file's metadata, and its version.
PHASED_PLAN_FORMAT = "dexkin.phased_plan"
_VERSION = 1

_FINGER_KINDS = ("lift", "move", "place")
_ARRAYS = ("t", "theta", "object_pose", "eta", "active", "chart", "sample_phase", "phase_kind",
           "phase_kind_names", "phase_finger", "phase_t0", "phase_t1", "finger_names",
           "contact_finger", "meta")


@dataclass(frozen=True)
class Phase:
    """One phase of a plan.

    Attributes:
        kind: one of :data:`PHASE_KINDS`.
        finger: the finger lifted, moved or placed; None for ``roll`` and ``slide``.
        t_start: start time.
        t_end: end time (> t_start).
    """

    kind: PhaseKind
    finger: str | None
    t_start: float
    t_end: float

    def __post_init__(self) -> None:
        if self.kind not in PHASE_KINDS:
            raise PlanningError(f"unknown phase kind {self.kind!r}; expected one of "
                                f"{', '.join(PHASE_KINDS)}")
        if self.kind in _FINGER_KINDS:
            if not isinstance(self.finger, str) or not self.finger:
                raise PlanningError(f"a {self.kind} phase names its finger; got "
                                    f"{self.finger!r}")
        elif self.finger is not None:
            raise PlanningError(f"a {self.kind} phase names no finger; got {self.finger!r}")
        t0, t1 = float(self.t_start), float(self.t_end)
        if not (np.isfinite(t0) and np.isfinite(t1) and t1 > t0):
            raise PlanningError(f"a phase needs finite times t_start < t_end; got "
                                f"{self.t_start!r}, {self.t_end!r}")
        object.__setattr__(self, "t_start", t0)
        object.__setattr__(self, "t_end", t1)


def _readonly(a: NDArray[Any]) -> NDArray[Any]:
    a = np.array(a)
    a.flags.writeable = False
    return a


@dataclass(frozen=True, eq=False)
class PhaseSamples:
    """The samples of one phase (S samples, n joint angles, m contacts); read-only copies.

    Attributes:
        t: ``(S,)`` times, strictly increasing, S ≥ 2.
        object_pose: ``(S, 4, 4)`` g_po.
        theta: ``(S, n)`` joint angles of the chain fingers, in finger order.
        eta: ``(S, m, 5)`` contact coordinates; NaN rows for inactive contacts.
        active: ``(S, m)`` which contacts are active (bool).
        chart: ``(S, m, 2)`` the object's and the finger's chart each η is in (0: the
            original; a :class:`~dexkin.trajectory.Trajectory`'s ``chart``); default zeros.
    """

    t: F
    object_pose: F
    theta: F
    eta: F
    active: B
    chart: NDArray[np.int64] | None = None

    def __post_init__(self) -> None:
        t = np.asarray(self.t, dtype=np.float64)
        if t.ndim != 1 or t.shape[0] < 2 or not np.all(np.isfinite(t)):
            raise PlanningError(f"phase samples need times t of shape (S,), S >= 2, finite; got "
                                f"shape {t.shape}")
        if np.any(np.diff(t) <= 0):
            raise PlanningError("phase sample times must increase strictly")
        S = t.shape[0]
        arrays: dict[str, NDArray[Any]] = {"t": t}
        for name, core in (("object_pose", (4, 4)), ("theta", None), ("eta", None)):
            a = np.asarray(getattr(self, name))
            if a.dtype.kind not in "fiu":
                raise PlanningError(f"phase samples {name} must be real numbers; got dtype "
                                    f"{a.dtype}")
            a = a.astype(np.float64)
            ok = a.ndim >= 1 and a.shape[0] == S
            if name == "object_pose":
                ok = ok and a.shape[1:] == core and bool(np.all(np.isfinite(a)))
            elif name == "theta":
                ok = ok and a.ndim == 2 and bool(np.all(np.isfinite(a)))
            else:
                ok = ok and a.ndim == 3 and a.shape[2] == 5
            if not ok:
                raise PlanningError(f"phase samples {name} has shape {a.shape} (or non-finite "
                                    f"entries); expected one row per sample ({S})")
            arrays[name] = a
        act = np.asarray(self.active)
        if act.dtype != np.bool_ or act.shape != arrays["eta"].shape[:2]:
            raise PlanningError(f"phase samples active must be bool of shape "
                                f"{arrays['eta'].shape[:2]}; got {act.dtype} {act.shape}")
        eta = arrays["eta"]
        finite = np.all(np.isfinite(eta), axis=-1)
        nan = np.all(np.isnan(eta), axis=-1)
        if np.any(act & ~finite) or np.any(~act & ~nan):
            raise PlanningError("eta rows must be finite for active contacts and NaN for "
                                "inactive ones")
        chart = (np.zeros(eta.shape[:2] + (2,), dtype=np.int64) if self.chart is None
                 else np.asarray(self.chart))
        if chart.dtype.kind not in "iu" or chart.shape != eta.shape[:2] + (2,):
            raise PlanningError(f"phase samples chart must be integers of shape "
                                f"{eta.shape[:2] + (2,)}; got {chart.dtype} {chart.shape}")
        for name, a in arrays.items():
            object.__setattr__(self, name, _readonly(a))
        object.__setattr__(self, "active", _readonly(act))
        object.__setattr__(self, "chart", _readonly(chart.astype(np.int64)))

    def __len__(self) -> int:
        return int(self.t.shape[0])


def roll_phase(trajectory: Any, *, kind: PhaseKind = "roll") -> tuple[Phase, PhaseSamples]:
    """A ``roll`` (or ``slide``) phase from a :class:`~dexkin.trajectory.Trajectory` or a Plan.

    Every contact is active; the arrays are the trajectory's own (copied).

    Raises:
        PlanningError: a plan without a trajectory, a kind that names a finger.
    """
    traj = getattr(trajectory, "trajectory", trajectory)
    if traj is None:
        raise PlanningError("the plan has no trajectory to wrap in a phase; simulate it first")
    if kind not in ("roll", "slide"):
        raise PlanningError(f"roll_phase makes roll or slide phases; got {kind!r}")
    samples = PhaseSamples(traj.t, traj.object_pose, traj.theta, traj.eta,
                           np.ones(traj.eta.shape[:2], dtype=bool), traj.chart)
    return Phase(kind, None, float(traj.t[0]), float(traj.t[-1])), samples


@dataclass(frozen=True, eq=False)
class PhasedPlan:
    """Phases in time order with their samples (module docstring for the rules).

    Attributes:
        phases: the phases.
        samples: one :class:`PhaseSamples` per phase.
        finger_names: the grasp's fingers, in order.
        contact_finger: ``(m,)`` the finger of each contact, in contact order.
        metadata: JSON-able details (planner, options, reports).
    """

    phases: tuple[Phase, ...]
    samples: tuple[PhaseSamples, ...]
    finger_names: tuple[str, ...]
    contact_finger: tuple[str, ...]
    metadata: Mapping[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        phases, samples = tuple(self.phases), tuple(self.samples)
        object.__setattr__(self, "phases", phases)
        object.__setattr__(self, "samples", samples)
        object.__setattr__(self, "finger_names", tuple(str(f) for f in self.finger_names))
        object.__setattr__(self, "contact_finger", tuple(str(f) for f in self.contact_finger))
        object.__setattr__(self, "metadata", dict(self.metadata))
        if not phases:
            raise PlanningError("a phased plan needs at least one phase")
        if len(samples) != len(phases):
            raise PlanningError(f"one PhaseSamples per phase: {len(phases)} phases, "
                                f"{len(samples)} samples")
        if not all(isinstance(p, Phase) for p in phases) or not all(
                isinstance(s, PhaseSamples) for s in samples):
            raise PlanningError("phases must be Phase values and samples PhaseSamples values")
        unknown = [f for f in self.contact_finger if f not in self.finger_names]
        if unknown:
            raise PlanningError(f"contacts name unknown fingers {unknown}; fingers: "
                                f"{list(self.finger_names)}")
        self._check_samples()
        self._check_sequence()

    def _check_samples(self) -> None:
        n = self.samples[0].theta.shape[1]
        m = len(self.contact_finger)
        for i, (p, s) in enumerate(zip(self.phases, self.samples, strict=True)):
            if s.theta.shape[1] != n or s.eta.shape[1] != m:
                raise PlanningError(f"phase {i} ({p.kind}) has {s.theta.shape[1]} joint angles "
                                    f"and {s.eta.shape[1]} contacts; the plan has {n} and {m}")
            if s.t[0] != p.t_start or s.t[-1] != p.t_end:
                raise PlanningError(f"phase {i} ({p.kind}) runs {p.t_start!r}..{p.t_end!r} but "
                                    f"its samples run {float(s.t[0])!r}..{float(s.t[-1])!r}")
            if i and self.phases[i - 1].t_end != p.t_start:
                raise PlanningError(f"phase {i} ({p.kind}) starts at {p.t_start!r}, not where "
                                    f"phase {i - 1} ends ({self.phases[i - 1].t_end!r})")

    def _check_sequence(self) -> None:
        lifted: str | None = None
        for i, (p, s) in enumerate(zip(self.phases, self.samples, strict=True)):
            if p.finger is not None and p.finger not in self.finger_names:
                raise PlanningError(f"phase {i} ({p.kind}) names unknown finger {p.finger!r}; "
                                    f"fingers: {list(self.finger_names)}")
            if lifted is not None and (p.kind not in ("move", "place") or p.finger != lifted):
                raise PlanningError(f"phase {i} ({p.kind}, finger {p.finger!r}) follows the "
                                    f"lift of finger {lifted!r}: only its move or place may")
            if lifted is None and p.kind in ("move", "place"):
                raise PlanningError(f"phase {i} ({p.kind} of finger {p.finger!r}) is not "
                                    "preceded by a lift of that finger")
            if p.kind == "lift":
                lifted = p.finger
            elif p.kind == "place":
                lifted = None
            if p.finger is None:
                continue
            mine = np.array([f == p.finger for f in self.contact_finger])
            held = s.active[:, mine]
            if p.kind == "place":
                bad = bool(np.any(held[:-1])) or not bool(np.all(held[-1]))
            else:
                bad = bool(np.any(held))
            if bad:
                raise PlanningError(f"phase {i} ({p.kind} of finger {p.finger!r}): a lifted "
                                    "finger has no active contact until placed (its contacts "
                                    "become active at the last sample of its place phase)")
        if lifted is not None:
            raise PlanningError(f"the plan ends with finger {lifted!r} lifted: a lift must be "
                                "followed by the place of that finger")

    def __repr__(self) -> str:
        kinds = ", ".join(p.kind if p.finger is None else f"{p.kind} {p.finger}"
                          for p in self.phases)
        return (f"<PhasedPlan: {len(self.phases)} phases ({kinds}), t {self.t_start:.4g}.."
                f"{self.t_end:.4g}>")

    @property
    def t_start(self) -> float:
        """Start time."""
        return self.phases[0].t_start

    @property
    def t_end(self) -> float:
        """End time."""
        return self.phases[-1].t_end

    def then(self, other: PhasedPlan) -> PhasedPlan:
        """This plan followed by ``other`` (same fingers and contacts; checked).

        Metadata are merged: lists under the same key are concatenated (e.g. the reports of
        successive gait steps under ``"gait"``); for other keys ``other``'s value wins.
        """
        if (other.finger_names, other.contact_finger) != (self.finger_names,
                                                          self.contact_finger):
            raise PlanningError("plans joined with then() must have the same fingers and "
                                "contacts")
        meta = dict(self.metadata)
        for key, value in other.metadata.items():
            old = meta.get(key)
            meta[key] = (old + value if isinstance(old, list) and isinstance(value, list)
                         else value)
        return PhasedPlan(self.phases + other.phases, self.samples + other.samples,
                          self.finger_names, self.contact_finger, meta)

    # ------------------------------------------------------------------ files
    def arrays(self) -> dict[str, NDArray[Any]]:
        """The plain arrays of the file format (module docstring)."""
        cat = {name: np.concatenate([getattr(s, name) for s in self.samples])
               for name in ("t", "theta", "object_pose", "eta", "active", "chart")}
        meta = {"format": PHASED_PLAN_FORMAT, "version": _VERSION,
                "metadata": dict(self.metadata)}
        return cat | {
            "sample_phase": np.concatenate([np.full(len(s), i, dtype=np.int64)
                                            for i, s in enumerate(self.samples)]),
            "phase_kind": np.array([PHASE_KINDS.index(p.kind) for p in self.phases],
                                   dtype=np.int8),
            "phase_kind_names": np.array(PHASE_KINDS),
            "phase_finger": np.array([p.finger or "" for p in self.phases], dtype=np.str_),
            "phase_t0": np.array([p.t_start for p in self.phases]),
            "phase_t1": np.array([p.t_end for p in self.phases]),
            "finger_names": np.array(self.finger_names, dtype=np.str_),
            "contact_finger": np.array(self.contact_finger, dtype=np.str_),
            "meta": np.array(json.dumps(meta)),
        }

    def save(self, path: str | os.PathLike[str], *, overwrite: bool = False) -> Path:
        """Write the plan to an ``.npz`` file of plain arrays, atomically.

        Raises:
            OutputError: the file exists and ``overwrite`` is False (or writing fails).
            PlanningError: metadata that JSON cannot write.
        """
        p = Path(path)
        try:
            arrays = self.arrays()
        except (TypeError, ValueError) as exc:
            raise PlanningError(f"the plan's metadata is not JSON-able ({exc})") from None
        with atomic_output(p, overwrite=overwrite) as tmp, open(tmp, "wb") as fh:
            np.savez_compressed(fh, **arrays)  # type: ignore[arg-type]
        return p

    @classmethod
    def load(cls, path: str | os.PathLike[str]) -> PhasedPlan:
        """Read a plan written by :meth:`save` (plain arrays only, never pickles).

        Raises:
            PlanningError: a missing file, not an npz, a missing or malformed array, or a plan
                that breaks the rules of the module docstring; the message names the file.
        """
        p = Path(path)
        if not p.is_file():
            raise PlanningError(f"no phased plan file {p} (missing or not a regular file)")
        try:
            with open(p, "rb") as fh:
                if fh.read(4) not in (b"PK\x03\x04", b"PK\x05\x06"):
                    raise PlanningError("not an .npz file (not a zip archive)")
                fh.seek(0)
                z = np.load(fh, allow_pickle=False)
                with z:
                    missing = [k for k in _ARRAYS if k not in z.files]
                    if missing:
                        raise PlanningError(f"no {', '.join(missing)} array(s)")
                    a = {k: np.array(z[k]) for k in _ARRAYS}
            return cls._from_arrays(a)
        except PlanningError as exc:
            raise PlanningError(f"{p} is not a dexkin phased plan file: {exc}") from None
        except (zipfile.BadZipFile, zlib.error, EOFError, OSError, ValueError, TypeError,
                KeyError, IndexError) as exc:
            raise PlanningError(f"{p} is not a dexkin phased plan file ({type(exc).__name__}: "
                                f"{exc})") from None

    @classmethod
    def _from_arrays(cls, a: Mapping[str, NDArray[Any]]) -> PhasedPlan:
        meta = json.loads(str(a["meta"]))
        if not isinstance(meta, dict) or meta.get("format") != PHASED_PLAN_FORMAT:
            raise PlanningError(f"its meta names no {PHASED_PLAN_FORMAT!r} format")
        if meta.get("version") != _VERSION:
            raise PlanningError(f"version {meta.get('version')!r}; this dexkin reads version "
                                f"{_VERSION}")
        names = tuple(str(x) for x in a["phase_kind_names"].reshape(-1))
        codes = a["phase_kind"]
        if codes.dtype.kind not in "iu" or codes.ndim != 1:
            raise PlanningError(f"phase_kind must be integer codes (P,); got {codes.dtype} "
                                f"{codes.shape}")
        if np.any(codes < 0) or np.any(codes >= len(names)):
            raise PlanningError(f"phase_kind codes {codes.tolist()} outside 0..{len(names) - 1}")
        P = codes.shape[0]
        fingers, t0, t1 = a["phase_finger"], a["phase_t0"], a["phase_t1"]
        if fingers.shape != (P,) or t0.shape != (P,) or t1.shape != (P,):
            raise PlanningError(f"phase_finger, phase_t0, phase_t1 must have shape ({P},); got "
                                f"{fingers.shape}, {t0.shape}, {t1.shape}")
        sp = a["sample_phase"]
        N = a["t"].shape[0] if a["t"].ndim == 1 else -1
        if sp.dtype.kind not in "iu" or sp.shape != (N,) or np.any(np.diff(sp) < 0):
            raise PlanningError("sample_phase must be non-decreasing integers, one per sample")
        if not np.array_equal(np.unique(sp), np.arange(P)):
            raise PlanningError(f"sample_phase must give every one of the {P} phases samples")
        phases = []
        for i in range(P):
            kind = names[int(codes[i])]
            if kind not in PHASE_KINDS:
                raise PlanningError(f"unknown phase kind {kind!r}")
            finger = str(fingers[i]) or None
            phases.append(Phase(kind, finger, float(t0[i]), float(t1[i])))
        samples = []
        for i in range(P):
            sel = sp == i
            samples.append(PhaseSamples(a["t"][sel], a["object_pose"][sel], a["theta"][sel],
                                        a["eta"][sel], a["active"][sel], a["chart"][sel]))
        md = meta.get("metadata", {})
        if not isinstance(md, dict):
            raise PlanningError("its metadata is not a JSON object")
        return cls(tuple(phases), tuple(samples),
                   tuple(str(x) for x in a["finger_names"].reshape(-1)),
                   tuple(str(x) for x in a["contact_finger"].reshape(-1)), md)
