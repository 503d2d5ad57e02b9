"""Where numba keeps the compiled kernels: a user cache folder, never the installed package.

The kernels are ``@njit(cache=True)``. Left to itself, numba writes their
compiled code (``*.nbi``, ``*.nbc``) to ``__pycache__`` beside the source,
that is inside ``site-packages/vrdemo/`` of a regular install. Those files
are not in pip's record of the install, so uninstalling it (as
``pip install -e .`` over ``pip install .`` does) leaves a
``site-packages/vrdemo/`` without its ``__init__.py``: a namespace package
that shadows the editable install, and every ``vrdemo`` then fails with
``cannot import name '__version__' from 'vrdemo' (unknown location)``.

So every module that imports numba imports this one first, and numba's
cache goes to the first of these folders that can be created and written to:

1. ``$NUMBA_CACHE_DIR`` or ``numba.config.CACHE_DIR``, if the user set one;
2. ``$XDG_CACHE_HOME/vrdemo/numba``, else ``~/.cache/vrdemo/numba``;
3. ``vrdemo-numba-UID`` in the temporary folder, if it is this user's alone
   (mode 0700), else a new private temporary folder (one a process).

If none can (nothing at all is writable), numba is left as it is and a
warning says so. The folder is numba's cache for the whole process, the
user's own ``cache=True`` functions included (numba has one such setting);
each source folder gets its own subfolder in it, so installs never mix.

How numba reads the setting: ``numba.core.config`` reads ``NUMBA_CACHE_DIR``
when numba is first imported, and again whenever the compiler's
``reload_config()`` finds the ``NUMBA_*`` environment changed; the cache
locator (``numba.core.caching.UserProvidedCacheLocator``) reads
``config.CACHE_DIR`` when a ``cache=True`` function is decorated, that is when
its module is imported. So both are set: ``config.CACHE_DIR`` for a numba the
program imported before vrdemo, the environment variable so that a reload
keeps the folder (and child processes use it too).
"""
from __future__ import annotations

import os
import tempfile
import warnings

from numba.core import config as _config

__all__ = ["CACHE_DIR", "candidates"]


def _writable(path: str) -> bool:
    """numba's own test of a cache folder: it can be created and a file written in it."""
    try:
        os.makedirs(path, exist_ok=True)
        tempfile.TemporaryFile(dir=path).close()
    except (OSError, ValueError):            # ValueError: a path numba could not use either (e.g. a NUL)
        return False
    return True


def _user_cache_home() -> str | None:
    """``$XDG_CACHE_HOME``, else ``~/.cache``; None if neither is an absolute path."""
    xdg = os.environ.get("XDG_CACHE_HOME", "")
    if os.path.isabs(xdg):                   # the XDG spec: a relative value is to be ignored
        return xdg
    home = os.path.expanduser("~")           # left as "~" when there is no home to expand to
    return os.path.join(home, ".cache") if os.path.isabs(home) else None


def _own_temp_dir() -> str | None:
    """This user's folder in the temporary folder, if it is theirs alone; None otherwise.

    numba's cache files are pickles, so a folder someone else could have made
    or could write to is not used.
    """
    try:
        tmp = tempfile.gettempdir()
    except OSError:                          # no usable temporary folder at all
        return None
    uid = os.getuid() if hasattr(os, "getuid") else None
    path = os.path.join(tmp, f"vrdemo-numba-{uid if uid is not None else os.getpid()}")
    try:
        os.makedirs(path, mode=0o700, exist_ok=True)
        st = os.stat(path)
    except OSError:
        return None
    if uid is not None and (st.st_uid != uid or st.st_mode & 0o022):
        return None
    return path


def candidates() -> list[str]:
    """The user's setting, if any, then the user cache folder: the folders tried first, in order."""
    found = [d for d in (os.environ.get("NUMBA_CACHE_DIR", ""), _config.CACHE_DIR) if d]
    home = _user_cache_home()
    if home is not None:
        found.append(os.path.join(home, "vrdemo", "numba"))
    return list(dict.fromkeys(found))


def _choose() -> str | None:
    for path in candidates():
        if _writable(path):
            return path
    path = _own_temp_dir()
    if path is not None and _writable(path):
        return path
    try:
        return tempfile.mkdtemp(prefix="vrdemo-numba-")
    except OSError:
        return None


def _configure() -> str | None:
    path = _choose()
    if path is None:
        warnings.warn("vrdemo: no writable folder for numba's cache; numba may write it beside the "
                      "installed package (set NUMBA_CACHE_DIR to a writable folder)", RuntimeWarning,
                      stacklevel=2)
        return None
    os.environ["NUMBA_CACHE_DIR"] = path
    _config.CACHE_DIR = path
    return path


#: the folder numba's cache goes to in this process (None: numba's own choice, see above)
CACHE_DIR: str | None = _configure()
