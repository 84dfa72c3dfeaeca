"""The trajectory of a grasp: samples of (θ, g_po, η) and what follows from them, plus events.

Arrays, for N samples, k contacts and n chain joints (free fingertips have no joint angles;
their poses are in ``tip_pose``):

| key | shape | meaning |
|---|---|---|
| ``t`` | (N,) | time |
| ``theta`` | (N, n) | joint angles of the chain fingers, in finger order |
| ``object_pose`` | (N, 4, 4) | g_po, palm → object |
| ``tip_pose`` | (N, k, 4, 4) | palm → body carrying each contact (link, fingertip, fixed body) |
| ``contact_point`` | (N, k, 3) | contact points, palm coordinates |
| ``contact_normal`` | (N, k, 3) | the object's outward normal there, palm axes |
| ``eta`` | (N, k, 5) | contact coordinates (in the chart given by ``chart``) |
| ``chart`` | (N, k, 2) | index of the object's and the finger's chart in use (0: the original) |
| ``closure_residual`` | (N,) | max over contacts of the closure residual (5), after correction |
| ``residual_before_correction`` | (N,) | the same before the correction of that step |
| ``theta_dot`` | (N, n_v) | the velocity inputs used from that sample on (all n_v = dof entries) |

Events are (time, kind, detail) records; ``kind`` is one of ``joint_limit``, ``contact_mode``,
``domain``, ``singular``, ``force_closure_lost``, ``chart_switch``, ``infeasible``.
"""

from __future__ import annotations

import csv
import json
import os
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from dexkin.exceptions import DexkinError

__all__ = ["ARRAY_KEYS", "Event", "Trajectory"]

F = NDArray[np.float64]

#: The arrays of a trajectory file, in order.
ARRAY_KEYS: tuple[str, ...] = (
    "t", "theta", "object_pose", "tip_pose", "contact_point", "contact_normal", "eta", "chart",
    "closure_residual", "residual_before_correction", "theta_dot",
)


@dataclass(frozen=True)
class Event:
    """Something that happened during a simulation.

    Attributes:
        time: when (refined by bisection inside the step where it happened).
        kind: what (see the module docstring).
        detail: a human-readable description (which joint, which contact, the margin).
        stopped: whether the simulation stopped there.
    """

    time: float
    kind: str
    detail: str
    stopped: bool = False


@dataclass(frozen=True, eq=False)
class Trajectory:
    """Samples of a simulated grasp (see the module docstring for the arrays)."""

    t: F
    theta: F
    object_pose: F
    tip_pose: F
    contact_point: F
    contact_normal: F
    eta: F
    chart: NDArray[np.int64]
    closure_residual: F
    residual_before_correction: F
    theta_dot: F
    events: tuple[Event, ...] = ()
    finger_names: tuple[str, ...] = ()
    contact_names: tuple[str, ...] = ()
    metadata: dict[str, object] = field(default_factory=dict)

    def __len__(self) -> int:
        return int(self.t.shape[0])

    @property
    def stopped_early(self) -> Event | None:
        """The event that stopped the simulation, if any."""
        for e in self.events:
            if e.stopped:
                return e
        return None

    # ------------------------------------------------------------------ files
    def save(self, path: str | os.PathLike[str], *, overwrite: bool = False,
             fmt: str | None = None) -> Path:
        """Write to ``.npz`` (default), ``.json`` or ``.csv`` (by suffix or ``fmt``).

        Raises:
            DexkinError: when the file exists and ``overwrite`` is False, or the format is unknown.
        """
        p = Path(path)
        kind = (fmt or p.suffix.lstrip(".") or "npz").lower()
        if p.exists() and not overwrite:
            raise DexkinError(f"{p} exists; refusing to overwrite it (pass overwrite=True / "
                              "--force)")
        meta = {"events": [e.__dict__ for e in self.events], "finger_names": self.finger_names,
                "contact_names": self.contact_names, "metadata": self.metadata}
        if kind == "npz":
            arrays = {k: getattr(self, k) for k in ARRAY_KEYS}
            with open(p, "wb") as fh:
                np.savez_compressed(fh, **arrays, meta=np.array(json.dumps(meta)))
        elif kind == "json":
            data = {k: getattr(self, k).tolist() for k in ARRAY_KEYS} | meta
            p.write_text(json.dumps(data))
        elif kind == "csv":
            self._write_csv(p)
        else:
            raise DexkinError(f"unknown trajectory format {kind!r}; use npz, json or csv")
        return p

    def _write_csv(self, p: Path) -> None:
        """One row per sample: t, residuals, θ, object position and quaternion, η per contact."""
        from dexkin.lie import so3

        q = so3.as_quaternion(self.object_pose[:, :3, :3])
        header = ["t", "closure_residual"]
        header += [f"theta_{j}" for j in range(self.theta.shape[1])]
        header += ["obj_x", "obj_y", "obj_z", "obj_qw", "obj_qx", "obj_qy", "obj_qz"]
        for k in range(self.eta.shape[1]):
            header += [f"c{k}_{n}" for n in ("u_o", "v_o", "u_f", "v_f", "psi")]
            header += [f"c{k}_p{a}" for a in "xyz"] + [f"c{k}_n{a}" for a in "xyz"]
        with open(p, "w", newline="") as fh:
            w = csv.writer(fh)
            w.writerow(header)
            for i in range(len(self)):
                row = [self.t[i], self.closure_residual[i], *self.theta[i],
                       *self.object_pose[i, :3, 3], *q[i]]
                for k in range(self.eta.shape[1]):
                    row += [*self.eta[i, k], *self.contact_point[i, k], *self.contact_normal[i, k]]
                w.writerow([f"{x:.17g}" for x in row])

    @classmethod
    def load(cls, path: str | os.PathLike[str]) -> Trajectory:
        """Read a ``.npz`` or ``.json`` trajectory written by :meth:`save`.

        Raises:
            DexkinError: when the file is missing or not a dexkin trajectory.
        """
        p = Path(path)
        if not p.exists():
            raise DexkinError(f"no such trajectory file: {p}")
        try:
            if p.suffix == ".json":
                data = json.loads(p.read_text())
                arrays = {k: np.asarray(data[k]) for k in ARRAY_KEYS}
                meta = {k: data[k] for k in ("events", "finger_names", "contact_names",
                                             "metadata")}
            else:
                with np.load(p, allow_pickle=False) as z:
                    arrays = {k: np.array(z[k]) for k in ARRAY_KEYS}
                    meta = json.loads(str(z["meta"]))
        except (KeyError, ValueError, OSError) as exc:
            raise DexkinError(f"{p} is not a dexkin trajectory file ({exc})") from None
        events = tuple(Event(**e) for e in meta["events"])
        return cls(**arrays, events=events, finger_names=tuple(meta["finger_names"]),
                   contact_names=tuple(meta["contact_names"]), metadata=dict(meta["metadata"]))
