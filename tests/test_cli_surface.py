"""The command line as a newcomer meets it: help that explains, errors of one class."""
import argparse
import importlib
import inspect
import pkgutil
import sys

import pytest

import vrdemo
from vrdemo.cli import build_parser, main
from vrdemo.reasoner.errors import VrdemoError


def _subparsers(parser):
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            return action.choices
    return {}


def test_every_option_of_every_command_has_help():
    missing = [f"{name} {' '.join(a.option_strings) or a.dest}"
               for name, sub in _subparsers(build_parser()).items()
               for a in sub._actions
               if not isinstance(a, argparse._HelpAction) and not (a.help or "").strip()]
    assert missing == []


def test_help_shows_real_defaults_and_no_markup(capsys):
    with pytest.raises(SystemExit):
        main(["--help"])
    out = capsys.readouterr().out
    assert "``" not in out and "demo" in out
    with pytest.raises(SystemExit):
        main(["demo", "--help"])
    out = " ".join(capsys.readouterr().out.split())
    assert "(default: truss_small)" in out and "(default: vrdemo-demo)" in out
    assert "(default: None)" not in out and "(default: False)" not in out


def test_a_query_file_given_as_the_query_is_read(tmp_path, capsys):
    graph = tmp_path / "g.ttl"
    graph.write_text("@prefix vr: <https://w3id.org/vrdemo/ontology#> .\n"
                     "<urn:x:s1> a vr:TaskStep ; vr:label \"Take\" .\n")
    q = tmp_path / "q.rq"
    q.write_text("SELECT ?a { ?s a vr:TaskStep ; vr:label ?a }")
    assert main(["query", str(graph), str(q), "--format", "csv"]) == 0
    assert capsys.readouterr().out.split() == ["a", "Take"]
    assert main(["query", str(graph), str(tmp_path / "none.rq")]) == 2
    assert "none.rq: no such file" in capsys.readouterr().err


def test_every_error_class_of_the_project_is_a_vrdemo_error():
    import vrdemo.reasoner
    import vrdemo.sim
    for pkg in (vrdemo, vrdemo.reasoner, vrdemo.sim):
        for m in pkgutil.walk_packages(pkg.__path__, pkg.__name__ + "."):
            if m.name != "vrdemo.__main__":
                importlib.import_module(m.name)
    errors = [cls for name, mod in list(sys.modules.items())
              if name.startswith("vrdemo.")
              for _, cls in inspect.getmembers(mod, inspect.isclass)
              if cls.__module__ == name and issubclass(cls, Exception)]
    assert len(errors) >= 9
    # private exceptions (a leading underscore) are control flow inside one module, never raised to users
    assert [c.__qualname__ for c in errors
            if not issubclass(c, VrdemoError) and not c.__name__.startswith("_")] == []
