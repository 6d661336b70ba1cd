"""Atomic file writes: every file uavfire writes appears whole or not at all.

Each writer writes to a hidden temporary name in the target directory and renames
it over the target (``os.replace`` is atomic on one file system), so a crash or a
failed write never leaves a half file; the temporary is removed on failure.
Readers of the results store ignore hidden files (pyarrow skips names starting
with ``.`` or ``_``).

Many writers may share the directory (jobs of one sweep on the hosts of a cluster,
over a shared file system): a temporary name holds the host, the process id and a
random part (:func:`temp_path`), so no two writers ever write the same temporary.
A file that several writers create with the same content (a city, which depends
only on its type and seed) is published with :func:`create_once`: the first one
to arrive wins and the others keep it.
"""

from __future__ import annotations

import errno
import os
import re
import secrets
import socket
import tempfile
from contextlib import contextmanager
from pathlib import Path

from uavfire.errors import ConfigError


def check_dir_writable(key: str, value, path=None) -> Path:
    """Refuse a directory that cannot hold new files, without creating anything.

    ``path`` (default ``value``) and every parent up to the first one that exists
    must be a directory or not exist yet, and the first existing one must be
    writable: the directory can then be created when the first file is written, so
    a run that fails before that leaves no empty directory behind.

    Raises
    ------
    ConfigError
        Naming ``key``, ``value`` and the part of ``path`` that is in the way.
    """
    path = Path(value if path is None else path)
    head = f"{key}={str(value)!r} is not allowed"
    p = path
    while not p.exists():
        if p.is_symlink():  # a dangling link: mkdir would fail only after the work
            raise ConfigError(f"{head}: {p} is a broken symbolic link; it must be a directory (created if missing)")
        if p.parent == p:
            break
        p = p.parent
    if p.exists() and not p.is_dir():
        what = "a file" if p.is_file() else "not a directory"
        raise ConfigError(f"{head}: {p} is {what}; it must be a directory (created if missing)")
    if not _can_create_in(p):
        raise ConfigError(f"{head}: {p} is not writable; it must be a directory this user can write")
    return path


def _can_create_in(d: Path) -> bool:
    """Whether a file can be created in directory ``d`` (tried: permission bits do not bind root, mounts may be read-only)."""
    if not os.access(d, os.W_OK | os.X_OK):
        return False
    try:
        fd, name = tempfile.mkstemp(prefix=".uavfire-probe-", dir=d)
    except OSError:
        return False
    os.close(fd)
    os.unlink(name)
    return True


def check_file_writable(key: str, value) -> Path:
    """Refuse a file path that is a directory or whose directory cannot be created or written."""
    path = Path(value)
    if path.is_dir():
        raise ConfigError(f"{key}={str(value)!r} is not allowed: it is a directory; it must name a file")
    check_dir_writable(key, value, path.parent)
    return path


def _host() -> str:
    return re.sub(r"[^A-Za-z0-9-]", "-", socket.gethostname().split(".")[0])[:40] or "host"


def unique_id() -> str:
    """``<host>-<pid>-<8 hex digits>``: distinct for every call, on every host sharing a file system."""
    return f"{_host()}-{os.getpid()}-{secrets.token_hex(4)}"


def temp_path(path) -> Path:
    """A hidden temporary name beside ``path`` that no other writer, on any host, uses."""
    path = Path(path)
    return path.with_name(f".{path.name}.{unique_id()}.tmp")


@contextmanager
def atomic_path(path):
    """Yield a temporary path beside ``path``; on success it replaces ``path``."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = temp_path(path)
    try:
        yield tmp
        os.replace(tmp, path)
    finally:
        if tmp.exists():
            tmp.unlink()


#: link(2) errors of file systems without hard links (then a rename publishes the file)
_NO_LINKS = {errno.EPERM, errno.EOPNOTSUPP, errno.ENOTSUP, errno.EMLINK, errno.EXDEV, errno.ENOSYS}


def create_once(path, write) -> bool:
    """Create ``path`` from ``write(tmp)`` unless another writer already did; True if this call created it.

    For a file several writers may produce at once with the same content: the
    temporary is hard-linked to ``path``, which fails when ``path`` exists, so the
    first writer's file stays and the others drop theirs (never a half file, never
    two writers replacing each other's file while a reader opens it). On a file
    system without hard links the temporary is renamed over ``path`` instead.
    """
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = temp_path(path)
    try:
        write(tmp)
        try:
            os.link(tmp, path)
        except FileExistsError:
            return False
        except OSError as exc:
            if exc.errno not in _NO_LINKS:
                raise
            os.replace(tmp, path)
        return True
    finally:
        if tmp.exists():
            tmp.unlink()


def write_text(text: str, path) -> Path:
    with atomic_path(path) as tmp:
        tmp.write_text(text)
    return Path(path)


def save_figure(fig, path, dpi: int = 120, close: bool = True) -> Path:
    """Save a matplotlib figure atomically (format from the extension) and close it (unless ``close`` is False)."""
    import matplotlib.pyplot as plt

    path = Path(path)
    try:
        with atomic_path(path) as tmp:
            fig.savefig(tmp, format=path.suffix.lstrip(".") or "png", dpi=dpi, bbox_inches="tight")
    finally:
        if close:
            plt.close(fig)
    return path


TABLE_FORMATS = {".parquet": "parquet", ".pq": "parquet", ".csv": "csv"}


def write_frame(df, path) -> Path:
    """Write a DataFrame atomically, Parquet or CSV by the extension (:data:`TABLE_FORMATS`)."""
    path = Path(path)
    fmt = TABLE_FORMATS.get(path.suffix.lower())
    if fmt is None:
        raise ValueError(f"{path}: unknown table extension {path.suffix!r}; allowed {', '.join(TABLE_FORMATS)}")
    with atomic_path(path) as tmp:
        if fmt == "parquet":
            df.to_parquet(tmp, index=False)
        else:
            df.to_csv(tmp, index=False)
    return path
