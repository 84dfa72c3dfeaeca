"""Reading the text files dexkin is given (scenarios, goals, URDFs): regular files, bounded size.

A file name in a scenario, a goal or a trajectory's metadata may point anywhere: a FIFO (reading
blocks forever), ``/dev/zero`` or ``/dev/urandom`` (reading never ends), a directory, a file of
gigabytes.  :func:`read_text_file` reads only **regular files** (after following symbolic links)
of at most ``max_bytes`` bytes, decodes UTF-8 and turns every failure into one error naming the
file.  The file is never opened when ``stat`` says it is not a regular file, and it is opened
non-blocking and checked again (``fstat``) before reading, so a file swapped for a FIFO in
between cannot block either.
"""

from __future__ import annotations

import os
import stat
from pathlib import Path

__all__ = ["MAX_TEXT_FILE_BYTES", "MAX_URDF_FILE_BYTES", "MAX_YAML_FILE_BYTES", "read_text_file"]

#: Default size bound of a text file (bytes).
MAX_TEXT_FILE_BYTES = 16 * 1024 * 1024
#: Size bound of a URDF file: 16 MiB (the shipped hands are 10 and 17 kB).
MAX_URDF_FILE_BYTES = 16 * 1024 * 1024
#: Size bound of a scenario or goal file: 1 MiB (the examples are at most 4 kB; PyYAML reads
#: about 0.1-1 MB/s, so a bigger file would take minutes).
MAX_YAML_FILE_BYTES = 1024 * 1024


def _kind(mode: int) -> str:
    for test, name in ((stat.S_ISDIR, "a directory"), (stat.S_ISFIFO, "a FIFO (named pipe)"),
                       (stat.S_ISCHR, "a character device"), (stat.S_ISBLK, "a block device"),
                       (stat.S_ISSOCK, "a socket")):
        if test(mode):
            return name
    return "not a regular file"


def _size(n: int) -> str:
    return f"{n / 1024**2:.3g} MiB" if n >= 1024**2 else f"{n} bytes"


def read_text_file(path: str | os.PathLike[str], what: str, error: type[Exception], *,
                   max_bytes: int = MAX_TEXT_FILE_BYTES) -> str:
    """Read a UTF-8 text file: a regular file of at most ``max_bytes`` bytes.

    Line ends are translated as :meth:`pathlib.Path.read_text` does (CR LF and CR become LF).

    Args:
        path: the file.
        what: what it should be, for the messages ("scenario file", "URDF file").
        error: the exception class to raise (a DexkinError subclass).
        max_bytes: the size bound.

    Raises:
        error: one line naming the file: not found, not a regular file (a directory, a FIFO, a
            device), larger than ``max_bytes``, unreadable, or not UTF-8.
    """
    if not isinstance(path, str | os.PathLike):
        raise error(f"a {what} name must be a path (str or os.PathLike); got a "
                    f"{type(path).__name__}")
    p = Path(path)
    try:
        st = os.stat(p)
    except FileNotFoundError:
        raise error(f"{what} not found: {p}") from None
    except ValueError:  # an embedded NUL byte
        raise error(f"{what} name {str(p)!r} contains a NUL byte") from None
    except OSError as exc:
        raise error(f"{p}: cannot read the {what}: {exc.strerror or exc}") from None
    if not stat.S_ISREG(st.st_mode):
        kind = _kind(st.st_mode)
        raise error(f"{p}: is {kind}, not a {what}" if kind.startswith("a ") else
                    f"{p}: {kind}; a {what} must be a regular file")
    if st.st_size > max_bytes:
        raise error(f"{p}: the {what} has {_size(st.st_size)}, more than the {_size(max_bytes)} "
                    "allowed")
    flags = os.O_RDONLY | getattr(os, "O_NONBLOCK", 0) | getattr(os, "O_CLOEXEC", 0)
    try:
        fd = os.open(p, flags)
    except OSError as exc:
        raise error(f"{p}: cannot read the {what}: {exc.strerror or exc}") from None
    try:
        st = os.fstat(fd)
        if not stat.S_ISREG(st.st_mode):
            raise error(f"{p}: is {_kind(st.st_mode)}, not a {what}")
        chunks: list[bytes] = []
        total = 0
        while True:
            chunk = os.read(fd, min(1 << 20, max_bytes + 1 - total))
            if not chunk:
                break
            chunks.append(chunk)
            total += len(chunk)
            if total > max_bytes:
                raise error(f"{p}: the {what} has more than the {_size(max_bytes)} allowed")
    except OSError as exc:
        raise error(f"{p}: cannot read the {what}: {exc.strerror or exc}") from None
    finally:
        os.close(fd)
    try:
        text = b"".join(chunks).decode("utf-8")
    except UnicodeDecodeError as exc:
        raise error(f"{p}: cannot read the {what}: not UTF-8 text (byte "
                    f"0x{exc.object[exc.start]:02x} at offset {exc.start})") from None
    return text.replace("\r\n", "\n").replace("\r", "\n")
