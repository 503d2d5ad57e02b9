"""Reading a user's text and JSON files with one-line errors that name the file and say what to do.

Models, plans, queries and rules come from files a user names; whatever is
wrong with one (no such file, a folder, not UTF-8, empty, not JSON) is said
in one line of the user's words, never in Python's, by the error class the
caller gives (the caller's module says which it raises).

>>> import tempfile, os
>>> p = os.path.join(tempfile.mkdtemp(), "m.json")
>>> open(p, "w").write("{")
1
>>> read_json_file(p, ValueError, what="model", hint="train one")
Traceback (most recent call last):
...
ValueError: ...m.json: line 1, column 2: not JSON; train one
"""
from __future__ import annotations

import json
from pathlib import Path

__all__ = ["read_text_file", "read_json_file"]


def _then(hint: str) -> str:
    return f"; {hint}" if hint else ""


def read_text_file(path, error: type[Exception], *, what: str = "file", hint: str = "") -> str:
    """The UTF-8 text of ``path``; otherwise ``error`` with one line naming it (``what`` names the
    kind of file, ``hint`` what the user can do)."""
    try:
        return Path(path).read_text(encoding="utf-8")
    except FileNotFoundError:
        raise error(f"{path}: no such {what}{_then(hint)}") from None
    except IsADirectoryError:
        raise error(f"{path}: a folder, not a {what}{_then(hint)}") from None
    except UnicodeDecodeError:
        raise error(f"{path}: not UTF-8 text, so not a {what}{_then(hint)}") from None
    except OSError as e:
        raise error(f"{path}: cannot read the {what} ({e.strerror or 'read error'})") from None


def read_json_file(path, error: type[Exception], *, what: str, hint: str = ""):
    """The JSON document of ``path`` (as :func:`read_text_file` reads it); ``error`` with one line
    naming the file, the line and column, for an empty file or one that is not JSON."""
    text = read_text_file(path, error, what=what, hint=hint)
    if not text.strip():
        raise error(f"{path}: empty file, not a {what}{_then(hint)}")
    try:
        return json.loads(text)
    except json.JSONDecodeError as e:
        raise error(f"{path}: line {e.lineno}, column {e.colno}: not JSON{_then(hint)}") from None
    except RecursionError:
        raise error(f"{path}: nested too deeply to be a {what}{_then(hint)}") from None
    except ValueError:                       # numbers too long to read, and the like
        raise error(f"{path}: not JSON{_then(hint)}") from None
