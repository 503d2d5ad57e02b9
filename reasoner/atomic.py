"""Output files that appear whole or not at all.

Every file vrdemo writes goes to a temporary name in the same folder and is
renamed into place only when complete; on any failure the temporary file is
removed and an older file at the path stays as it was. Permissions follow
the umask, like a file opened the ordinary way.

>>> import os, tempfile
>>> p = os.path.join(tempfile.mkdtemp(), "out.txt")
>>> with atomic_write(p) as f:
...     _ = f.write("whole")
>>> open(p).read()
'whole'
"""
from __future__ import annotations

import os
import tempfile
from contextlib import contextmanager
from pathlib import Path

__all__ = ["AtomicFile", "atomic_write", "atomic_path"]


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


def _temp_beside(path: Path, keep_suffix: bool) -> str:
    folder = path.parent if str(path.parent) else Path(".")
    if not folder.is_dir():
        raise FileNotFoundError(2, "no such folder", str(folder))
    suffix = f".part{path.suffix}" if keep_suffix else ".part"
    fd, tmp = tempfile.mkstemp(prefix=f".{path.stem}.", suffix=suffix, dir=folder)
    os.close(fd)
    return tmp


def _commit(tmp: str, path: Path):
    try:
        os.chmod(tmp, 0o666 & ~_umask())
        os.replace(tmp, path)
    except BaseException:
        _discard(tmp)
        raise


def _discard(tmp: str):
    try:
        os.unlink(tmp)
    except OSError:
        pass


class AtomicFile:
    """An open file under a temporary name: :meth:`commit` renames it into place, :meth:`abort` removes it."""

    def __init__(self, path, mode: str = "w", *, encoding: str | None = "utf-8",
                 newline: str | None = None, buffering: int = -1):
        self.path = Path(path)
        self.tmp = _temp_beside(self.path, keep_suffix=False)
        if "b" in mode:
            self.f = open(self.tmp, mode, buffering=buffering)
        else:
            self.f = open(self.tmp, mode, encoding=encoding, newline=newline, buffering=buffering)

    def commit(self):
        try:
            self.f.close()
        except BaseException:
            _discard(self.tmp)
            raise
        _commit(self.tmp, self.path)

    def abort(self):
        try:
            self.f.close()
        finally:
            _discard(self.tmp)


@contextmanager
def atomic_write(path, mode: str = "w", **kw):
    """``with atomic_write(path) as f:`` -- the file appears at ``path`` when the block ends well."""
    af = AtomicFile(path, mode, **kw)
    try:
        yield af.f
    except BaseException:
        af.abort()
        raise
    af.commit()


@contextmanager
def atomic_path(path):
    """A temporary path (same folder, same extension) for writers that take a file name."""
    path = Path(path)
    tmp = _temp_beside(path, keep_suffix=True)
    try:
        yield tmp
    except BaseException:
        _discard(tmp)
        raise
    _commit(tmp, path)
