"""The examples in the docstrings run, and show what they say (doctest)."""
import doctest
import importlib
import pkgutil

import pytest

import vrdemo
import vrdemo.reasoner
import vrdemo.sim

MODULES = sorted(m.name for pkg in (vrdemo, vrdemo.reasoner, vrdemo.sim)
                 for m in pkgutil.iter_modules(pkg.__path__, pkg.__name__ + ".")
                 if not m.ispkg and m.name != "vrdemo.__main__")


def test_the_modules_are_found():
    assert {"vrdemo.cli", "vrdemo.reasoner.sparql", "vrdemo.reasoner.taskgraph", "vrdemo.sim.snap"} <= set(MODULES)


@pytest.mark.parametrize("name", MODULES)
def test_docstring_examples(name):
    module = importlib.import_module(name)
    result = doctest.testmod(module, optionflags=doctest.ELLIPSIS, report=True)
    assert result.failed == 0, f"{result.failed} of {result.attempted} examples in {name} failed (printed above)"
