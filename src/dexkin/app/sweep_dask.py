"""Where a sweep's chunks run: the schedulers (Dask or this process) and the progress display.

:func:`_scheduler_kind` reads the ``scheduler`` argument of :func:`dexkin.app.sweep.run_sweep`
(:data:`SCHEDULERS`, or a Dask scheduler address); :func:`_dask_client` gives the
``distributed.Client`` to run on — the current one, one connected to an address, or a new
local cluster listening on the loopback interface only (:data:`LOCAL_HOST`), with TLS when
``cryptography`` is installed (:func:`_local_security`) — or none (run in this process).
:class:`_Progress` is the progress display on stderr.  The security notes are in the docstring
of :mod:`dexkin.app.sweep` and in docs/security.md.
"""

from __future__ import annotations

import logging
import os
import re
import sys
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from typing import Any

from dexkin.exceptions import SchedulerError

__all__ = ["LOCAL_HOST", "SCHEDULERS"]

#: The named schedulers (anything else is taken as a scheduler address).
SCHEDULERS = ("auto", "dask", "inprocess", "local")
#: The interface the local cluster listens on.
LOCAL_HOST = "127.0.0.1"
_ADDRESS = re.compile(r"^([a-z][a-z0-9+.-]*://.+|[A-Za-z0-9_.\-\[\]:]+:\d+)$")


# ----------------------------------------------------------------------------- progress


class _Progress:
    """The progress display: a callable, a rich bar (stderr is a terminal), lines, or nothing."""

    def __init__(self, progress: bool | Callable[[int, int], None], total: int,
                 done: int) -> None:
        self.total, self.done = total, done
        self.callback = progress if callable(progress) else None
        self.enabled = progress is True
        self._bar: Any = None
        self._task: Any = None

    def start(self) -> None:
        if not self.enabled or self.done >= self.total:
            return
        isatty = getattr(sys.stderr, "isatty", None)
        if isatty is not None and isatty():
            try:
                from rich.console import Console
                from rich.progress import (
                    BarColumn,
                    MofNCompleteColumn,
                    Progress,
                    TextColumn,
                    TimeElapsedColumn,
                    TimeRemainingColumn,
                )
            except ImportError:
                pass
            else:
                self._bar = Progress(TextColumn("sweep"), BarColumn(), MofNCompleteColumn(),
                                     TextColumn("chunks"), TimeElapsedColumn(),
                                     TimeRemainingColumn(), console=Console(stderr=True))
                self._bar.start()
                self._task = self._bar.add_task("sweep", total=self.total,
                                                completed=self.done)
                return
        if self.done:
            self._line(f"sweep: resuming, {self.done}/{self.total} chunks already done")

    @staticmethod
    def _line(text: str) -> None:
        sys.stderr.write(text + "\n")
        sys.stderr.flush()

    def advance(self) -> None:
        self.done += 1
        if self.callback is not None:
            self.callback(self.done, self.total)
        elif self._bar is not None:
            self._bar.advance(self._task)
        elif self.enabled:
            self._line(f"sweep: {self.done}/{self.total} chunks "
                       f"({100 * self.done // self.total}%)")

    def stop(self) -> None:
        if self._bar is not None:
            self._bar.stop()
            self._bar = None


# ----------------------------------------------------------------------------- schedulers


def _scheduler_kind(scheduler: str) -> str:
    """``"inprocess"``, ``"auto"``, ``"dask"`` or ``"address"``; raises on anything else."""
    s = str(scheduler).strip()
    if s.lower() in ("inprocess", "local"):
        return "inprocess"
    if s.lower() in ("auto", "dask"):
        return s.lower()
    if _ADDRESS.match(s):
        return "address"
    raise SchedulerError(f"scheduler must be 'auto', 'dask', 'inprocess' (or 'local') or a Dask "
                         f"scheduler address such as tcp://host:8786; got {scheduler!r}")


@contextmanager
def _dask_client(kind: str, address: str, client: Any, n_tasks: int,
                 connect_timeout: float) -> Iterator[tuple[Any, str]]:
    """A ``distributed.Client`` and its description, or ``(None, "inprocess")`` (fallback)."""
    if client is not None:
        yield client, "the given Dask client"
        return
    try:
        import distributed
    except ImportError:
        if kind == "auto":
            sys.stderr.write('note: dask.distributed is not installed; running the sweep in '
                             'this process (pip install "dask[distributed]" for parallel '
                             'chunks)\n')
            sys.stderr.flush()
            yield None, "inprocess"
            return
        raise SchedulerError(f"scheduler {address!r} needs dask.distributed: pip install "
                             '"dask[distributed]" (or use --scheduler inprocess)') from None
    if kind == "address":
        try:
            cl = distributed.Client(address, timeout=connect_timeout)
        except Exception as exc:  # OSError (timeout, refused), ValueError (bad address), ...
            raise SchedulerError(f"cannot connect to the Dask scheduler at {address!r} within "
                                 f"{connect_timeout:g} s ({type(exc).__name__}: {exc})"
                                 ) from None
        try:
            yield cl, address
        finally:
            cl.close()
        return
    current: Any = None
    try:
        current = distributed.get_client()
    except ValueError:
        pass
    if current is not None:
        yield current, "the current Dask client"
        return
    n = max(1, min(os.cpu_count() or 1, n_tasks))
    security = _local_security()
    kwargs: dict[str, Any] = {
        "n_workers": n, "threads_per_worker": 1, "processes": True,
        "host": LOCAL_HOST,  # scheduler, nannies and workers listen on the loopback only
        "dashboard_address": None, "worker_dashboard_address": None,  # no dashboards ...
        # ... but the scheduler always runs an HTTP server (on 8787 unless told otherwise):
        # an ephemeral loopback port, and (below) no routes at all
        "scheduler_kwargs": {"dashboard": False, "dashboard_address": f"{LOCAL_HOST}:0"},
        "memory_limit": "auto", "silence_logs": logging.ERROR}
    if security is not None:
        kwargs.update(protocol="tls://", security=security)
    try:
        import dask

        with dask.config.set({"distributed.scheduler.http.routes": [],
                              "distributed.worker.http.routes": []}):
            cluster = distributed.LocalCluster(**kwargs)
    except Exception as exc:
        raise SchedulerError(f"cannot start a local Dask cluster: {exc} (use --scheduler "
                             "inprocess)") from None
    how = "TLS" if security is not None else "TCP"
    try:
        with distributed.Client(cluster, security=security) as cl:
            yield cl, f"local cluster ({n} workers, {how} on {LOCAL_HOST})"
    finally:
        cluster.close()


def _local_security() -> Any:
    """Temporary TLS credentials for the local cluster (None without ``cryptography``)."""
    try:
        from distributed.security import Security

        return Security.temporary()
    except ImportError:
        return None

