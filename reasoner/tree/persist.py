"""Model files: the activity model (and a lone C4.5 tree) as JSON, written atomically.

An activity model file has ``"format": "vrdemo-activity-model"``; each C4.5
tree in it is :meth:`~.c45.C45.to_dict`'s form (``"format":
"vrdemo.c45/1"``), and a tree learnt alone (from a table of other attributes
than the model's) is written in that same form by :func:`save_tree`.
"""
from __future__ import annotations

import json
import os
from importlib import resources
from pathlib import Path

from ..atomic import atomic_write
from ..rules import FEATURES, SCOPES, Rules
from ..text_files import read_json_file
from .c45 import C45, C45_FORMAT
from .cart import TableTree
from .model import ALGORITHMS, MODEL_FORMAT, ActivityModel, ModelError

__all__ = ["default_model_path", "save_model", "load_model", "save_tree", "load_tree"]


def default_model_path() -> Path:
    """The packaged model, learnt from the shipped examples."""
    return Path(str(resources.files("vrdemo.reasoner"))) / "models" / "default.json"


def _write_json(obj: dict, path: str | os.PathLike) -> None:
    data = json.dumps(obj, indent=1, sort_keys=True)
    with atomic_write(Path(path)) as f:
        f.write(data + "\n")


#: What a user does to get a file each loader reads (said after what is wrong with one).
_MODEL_HINT = "a model is the JSON file that vrdemo train RECORDINGS -o MODEL.json writes"
_TREE_HINT = "a lone tree is the JSON file that vrdemo train TABLE -o TREE.json writes"
#: The ``version`` of the model files this vrdemo reads (and :meth:`~.model.ActivityModel.to_dict` writes).
MODEL_VERSION = 1
#: How messages name each scope's tree.
_TREE_NAMES = {"hand": "one-hand", "both": "two-hand"}
_BROKEN = (KeyError, TypeError, ValueError, AttributeError, IndexError, RecursionError)


def _shown(x) -> str:
    """A JSON value as the file writes it, short (``"c45"``, ``7``, ``null``)."""
    try:
        s = json.dumps(x, ensure_ascii=False)
    except (TypeError, ValueError):
        s = str(x)
    return s if len(s) <= 40 else s[:37] + "..."


def _read_json(path: Path, what: str, hint: str):
    """The JSON document of a ``what`` file, or a one-line :class:`ModelError` naming it."""
    return read_json_file(path, ModelError, what=f"{what} file", hint=hint)


def _not_in_form(e: Exception) -> str:
    """What a tree's reading stumbled on, in the file's terms: the entry it lacks, if that is it."""
    if isinstance(e, KeyError) and e.args and isinstance(e.args[0], str):
        return f"no '{e.args[0]}' entry"
    return "not in the form vrdemo writes"


def _format_of(d, expected: str) -> str:
    """Why a document is not of format ``expected``: no JSON object, no ``format``, or another."""
    if not isinstance(d, dict):
        return "the file is not a JSON object"
    if "format" not in d:
        return "no 'format' entry"
    return f"its 'format' is {_shown(d['format'])}, not {_shown(expected)}"


def save_model(model: ActivityModel, path: str | os.PathLike) -> None:
    """Write the model as JSON (temporary file, then rename)."""
    _write_json(model.to_dict(), path)


def save_tree(tree: C45, path: str | os.PathLike) -> None:
    """Write a fitted C4.5 tree as JSON in its own form (temporary file, then rename)."""
    _write_json(tree.to_dict(), path)


def load_tree(path: str | os.PathLike) -> C45:
    """Read a tree written by :func:`save_tree`."""
    path = Path(path)
    d = _read_json(path, "tree", _TREE_HINT)
    if not isinstance(d, dict) or d.get("format") != C45_FORMAT:
        raise ModelError(f"{path}: not a vrdemo C4.5 tree ({_format_of(d, C45_FORMAT)}); "
                         f"{_TREE_HINT}")
    try:
        return C45.from_dict(d)
    except _BROKEN as e:
        raise ModelError(f"{path}: broken tree: {_not_in_form(e)}; {_TREE_HINT}") from None


def load_model(path: str | os.PathLike | None, rules: Rules) -> ActivityModel:
    """Read a model saved by :func:`save_model` (``None``: the packaged default).

    Raises
    ------
    ModelError
        One line naming the file, what is wrong with it and how to get a model.
    """
    path = Path(path) if path is not None else default_model_path()
    d = _read_json(path, "model", _MODEL_HINT)
    if isinstance(d, dict) and d.get("format") == C45_FORMAT:
        raise ModelError(f"{path}: a lone C4.5 tree, not a vrdemo activity model; {_MODEL_HINT}")
    if not isinstance(d, dict) or d.get("format") != MODEL_FORMAT:
        raise ModelError(f"{path}: not a vrdemo activity model ({_format_of(d, MODEL_FORMAT)}); "
                         f"{_MODEL_HINT}")
    version = d.get("version")
    if type(version) is not int or version != MODEL_VERSION:
        said = f"model version {_shown(version)} not supported" if "version" in d else "no 'version' entry"
        raise ModelError(f"{path}: {said}, this vrdemo reads version {MODEL_VERSION}; "
                         f"train one with vrdemo train RECORDINGS -o MODEL.json")
    algorithm = d.get("algorithm")
    if not isinstance(algorithm, str) or algorithm not in ALGORITHMS:
        raise ModelError(f"{path}: unknown algorithm {_shown(algorithm)} (this vrdemo reads "
                         f"{', '.join(ALGORITHMS)}); {_MODEL_HINT}")
    if not isinstance(d.get("trees"), dict):
        said = "no 'trees' entry" if "trees" not in d else "its 'trees' is not a JSON object"
        raise ModelError(f"{path}: not a vrdemo model: {said}; {_MODEL_HINT}")
    features = d.get("features", {})
    if not isinstance(features, dict):
        raise ModelError(f"{path}: broken model: its 'features' is not a JSON object; {_MODEL_HINT}")
    trees = {}
    for scope in SCOPES:
        td = d["trees"].get(scope)
        if td is None:
            trees[scope] = None
            continue
        where = f"{path}: broken model: the {_TREE_NAMES.get(scope, scope)} tree"
        if not isinstance(td, dict):
            raise ModelError(f"{where} is not a JSON object; {_MODEL_HINT}")
        if algorithm == "c45" and td.get("format") != C45_FORMAT:
            raise ModelError(f"{where} is not a C4.5 tree ({_format_of(td, C45_FORMAT)}); "
                             f"{_MODEL_HINT}")
        tables = d.get("tables")
        if algorithm == "cart" and not (isinstance(tables, dict) and scope in tables):
            raise ModelError(f"{where} has no table (a CART model has a 'tables' entry for each tree); "
                             f"{_MODEL_HINT}")
        try:
            trees[scope] = (C45.from_dict(td) if algorithm == "c45"
                            else TableTree(scope, tables[scope], td.get("text", "")))
        except _BROKEN as e:
            raise ModelError(f"{where}: {_not_in_form(e)}; {_MODEL_HINT}") from None
        used = features.get(scope)
        missing = [f for f in FEATURES[scope] if not isinstance(used, list) or f not in used]
        if missing:
            raise ModelError(f"{path}: the {_TREE_NAMES.get(scope, scope)} tree was learnt from other attributes "
                             f"than this vrdemo's ({', '.join(missing)} not in its 'features'); {_MODEL_HINT}")
    try:
        return ActivityModel(trees, algorithm, rules, d.get("info"))
    except _BROKEN:
        raise ModelError(f"{path}: broken model: its trees are not in the form vrdemo writes; "
                         f"{_MODEL_HINT}") from None
