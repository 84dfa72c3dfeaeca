"""Atomic output files: every file dexkin writes goes through :func:`atomic_output`.

A file is written under a temporary name in the target's folder, flushed and ``fsync``-ed, and
only then moved to the target name (``os.link`` when an existing file must not be replaced, so
that a file that appeared in the meantime is refused, else ``os.replace``), and the folder is
``fsync``-ed.  So the target name holds either nothing (or the user's previous file) or the
complete new file: an interrupted process (SIGINT, SIGTERM, SIGKILL, a full disk, a file-size
limit) never leaves a truncated file under the target name.  On any failure the temporary file
is removed and an :class:`OutputError` naming the target (never the temporary) is raised; only
SIGKILL (which no process can catch) can leave a temporary behind, a hidden file named
``.<target name>.<random>.tmp<suffix>`` next to the target.

Existing files are replaced only with ``overwrite=True`` (the CLI's ``--force``), and only if
they are regular files: a directory, a device (``/dev/null``), a FIFO or a socket is refused.  A
symbolic link at the target name (to a regular file) is replaced by the new file; the file it
pointed to is left as it was.
"""

from __future__ import annotations

import errno
import os
import secrets
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import IO, Any

from dexkin.exceptions import DexkinError, OutputError

__all__ = ["TEMP_MARKER", "OutputError", "atomic_output", "check_output", "write_atomic"]

#: Part of every temporary file name (``.<name>.<random>.tmp<suffix>``).
TEMP_MARKER = ".tmp"
#: At most this many characters of the target's name go into the temporary name (file names
#: are limited to 255 bytes; the temporary adds a prefix and a suffix).
_NAME_KEEP = 100
#: The temporary name keeps the target's suffix (writers such as ffmpeg and Pillow choose the
#: format by it) when it is at most this long.
_SUFFIX_KEEP = 16


def _exists(p: Path) -> OutputError:
    """The refusal to replace a user's file (the CLI's option; in Python ``overwrite=True``)."""
    return OutputError(f"{p} exists; refusing to overwrite it (pass --force)")


def check_output(path: str | os.PathLike[str], *, overwrite: bool = False) -> Path:
    """Check before any work that ``path`` can be written.

    Args:
        path: the file to write.
        overwrite: allow replacing an existing regular file.

    Returns:
        The path.

    Raises:
        OutputError: the folder does not exist or is not writable, the target is a directory
            or another non-regular file, or it exists and ``overwrite`` is False.
    """
    p = Path(path)
    if p.name in ("", ".", ".."):
        raise OutputError(f"cannot write {str(path)!r}: not a file name")
    parent = p.parent
    if not parent.is_dir():
        raise OutputError(f"the directory {parent} (of {p.name}) does not exist")
    if os.path.lexists(p):
        if p.is_dir():
            raise OutputError(f"{p} is a directory")
        if not p.is_file():
            raise OutputError(f"{p} exists and is not a regular file (a device, FIFO, socket "
                              "or broken link); refusing to replace it")
        if not overwrite:
            raise _exists(p)
    if not os.access(parent, os.W_OK | os.X_OK):
        raise OutputError(f"cannot write {p}: permission denied (the directory {parent} is not "
                          "writable)")
    return p


def _temporary(target: Path) -> tuple[Path, int]:
    """Create ``.<name>.<random>.tmp<suffix>`` next to ``target`` (mode 0666 less the umask)."""
    suffix = target.suffix if len(target.suffix) <= _SUFFIX_KEEP else ""
    flags = os.O_WRONLY | os.O_CREAT | os.O_EXCL | getattr(os, "O_CLOEXEC", 0)
    for _ in range(100):
        tmp = target.with_name(f".{target.name[:_NAME_KEEP]}.{secrets.token_hex(4)}"
                               f"{TEMP_MARKER}{suffix}")
        try:
            return tmp, os.open(tmp, flags, 0o666)
        except FileExistsError:
            continue
    raise OutputError(f"cannot write {target}: no free temporary name")  # pragma: no cover


def _fsync_dir(folder: Path) -> None:
    """Make a rename in ``folder`` durable (not every file system supports it)."""
    try:
        fd = os.open(folder, os.O_RDONLY)
    except OSError:  # pragma: no cover - platform dependent
        return
    try:
        os.fsync(fd)
    except OSError:  # pragma: no cover - platform dependent
        pass
    finally:
        os.close(fd)


def _publish(tmp: Path, target: Path, overwrite: bool) -> None:
    """Move the complete temporary file to the target name."""
    if os.path.lexists(target) and not target.is_file():
        raise OutputError(f"{target} exists and is not a regular file; refusing to replace "
                          "it")
    if overwrite:
        os.replace(tmp, target)
        return
    try:  # atomic and never replaces: a file created since check_output is kept
        os.link(tmp, target)
    except FileExistsError:
        raise _exists(target) from None
    except OSError as exc:
        if exc.errno not in (errno.EPERM, errno.ENOTSUP, errno.EOPNOTSUPP, errno.EXDEV,
                             errno.EMLINK, errno.ENOSYS):
            raise
        if os.path.lexists(target):  # no hard links here: the check, then the rename
            raise _exists(target) from None
        os.replace(tmp, target)
        return
    os.unlink(tmp)


def _message(exc: BaseException, tmp: Path, target: Path) -> str:
    """The error's text with the temporary name replaced by the target's."""
    if isinstance(exc, OSError) and exc.strerror:
        text = exc.strerror
    else:
        text = str(exc) or type(exc).__name__
    for name in (str(tmp), tmp.name):
        text = text.replace(name, str(target))
    return text


@contextmanager
def atomic_output(path: str | os.PathLike[str], *, overwrite: bool = False) -> Iterator[Path]:
    """Write a file atomically: yield a temporary path to write, then move it into place.

    The caller writes the whole file to the yielded path (by any means: ``open``, NumPy,
    Pillow, an ffmpeg process); when the ``with`` block ends without an error the file is
    ``fsync``-ed and moved to ``path``.

    Args:
        path: the target file.
        overwrite: allow replacing an existing regular file (checked again at the end).

    Yields:
        The temporary file's path (in the target's folder, with the target's suffix).

    Raises:
        OutputError: :func:`check_output` refuses the target, or writing, syncing or moving
            fails (the temporary is removed; the message names the target).  A
            :class:`~dexkin.exceptions.DexkinError` raised by the writer is re-raised as it is
            (after the clean-up), and so are KeyboardInterrupt and SystemExit.
    """
    target = check_output(path, overwrite=overwrite)
    tmp, fd = _temporary(target)
    os.close(fd)
    try:
        yield tmp
        fd = os.open(tmp, os.O_RDONLY)
        try:
            os.fsync(fd)
        finally:
            os.close(fd)
        _publish(tmp, target, overwrite)
    except BaseException as exc:
        try:
            tmp.unlink(missing_ok=True)
        except OSError:  # pragma: no cover - nothing more can be done
            pass
        if isinstance(exc, DexkinError) or not isinstance(exc, Exception):
            raise
        raise OutputError(f"cannot write {target}: {_message(exc, tmp, target)}") from exc
    _fsync_dir(target.parent)


def write_atomic(path: str | os.PathLike[str], data: str | bytes | Callable[[IO[Any]], None],
                 *, overwrite: bool = False, encoding: str = "utf-8",
                 newline: str | None = None) -> Path:
    """Write text, bytes, or whatever ``data(file)`` writes, atomically to ``path``.

    Args:
        path: the target file.
        data: a ``str`` (written with ``encoding``), ``bytes``, or a function given the open
            binary file to write to.
        overwrite: allow replacing an existing regular file.
        encoding: the encoding of text ``data``.
        newline: newline translation of text ``data`` (as for :func:`open`).

    Returns:
        The path written.

    Raises:
        OutputError: as :func:`atomic_output`.
    """
    with atomic_output(path, overwrite=overwrite) as tmp:
        if isinstance(data, str):
            with open(tmp, "w", encoding=encoding, newline=newline) as fh:
                fh.write(data)
        elif isinstance(data, bytes | bytearray | memoryview):
            with open(tmp, "wb") as fh:
                fh.write(data)
        else:
            with open(tmp, "wb") as fh:
                data(fh)
    return Path(path)
