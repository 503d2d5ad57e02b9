"""The architecture's import contracts (pyproject's [tool.importlinter]) hold.

The project installs its top-level folders as subpackages of ``vrdemo``
(``reasoner/`` is ``vrdemo.reasoner``), a layout import-linter cannot walk in
an editable install. So the Python files are laid out in a temporary folder
as an installed wheel has them, and import-linter reads that.
"""
import shutil
import subprocess
import sys
import tomllib
from pathlib import Path

import pytest

pytest.importorskip("importlinter")          # a test dependency ([test] extra), not the project's

ROOT = Path(__file__).resolve().parent.parent


def _lay_out(dest: Path) -> Path:
    config = tomllib.loads((ROOT / "pyproject.toml").read_text())
    for package, folder in config["tool"]["setuptools"]["package-dir"].items():
        target = dest.joinpath(*package.split("."))
        for src in (ROOT / folder).rglob("*.py"):
            rel = src.relative_to(ROOT / folder)
            if package == "vrdemo" and len(rel.parts) > 1 and \
                    f"vrdemo.{rel.parts[0]}" not in config["tool"]["setuptools"]["packages"]:
                continue                     # vrdemo/ holds the CLI's modules and the packages listed
            (target / rel).parent.mkdir(parents=True, exist_ok=True)
            shutil.copyfile(src, target / rel)
    return dest


def _lint(tree: Path) -> subprocess.CompletedProcess:
    code = "import sys; from importlinter.cli import lint_imports_command; sys.exit(lint_imports_command())"
    return subprocess.run([sys.executable, "-c", code, "--config", str(ROOT / "pyproject.toml"),
                           "--no-cache"], cwd=tree, capture_output=True, text=True, timeout=300,
                          env={"PYTHONPATH": str(tree), "PATH": "/usr/bin:/bin"})


def test_the_import_contracts_hold(tmp_path):
    run = _lint(_lay_out(tmp_path))
    assert run.returncode == 0, run.stdout[-3000:] + run.stderr[-2000:]
    assert "Contracts: " in run.stdout and " broken" in run.stdout and "0 broken" in run.stdout


def test_a_reasoner_module_importing_pybullet_breaks_the_contract(tmp_path):
    tree = _lay_out(tmp_path)
    (tree / "vrdemo" / "reasoner" / "leak.py").write_text("import pybullet\n")
    run = _lint(tree)
    assert run.returncode != 0 and "vrdemo.reasoner.leak -> pybullet" in run.stdout
