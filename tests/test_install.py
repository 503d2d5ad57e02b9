"""The README's two install commands, run one after the other in either order, leave a working vrdemo.

    pip install . && vrdemo demo
    pip install -e ".[test]" && python3 -m pytest -n 2 -q

Each order runs in a fresh venv, from a copy of the project (the files git
tracks, and those it would add), so nothing is written into the checkout.
After each, every ``vrdemo`` command runs, and numba has put no compiled
kernels (``*.nbi``, ``*.nbc``) into the installed package: files pip does not
record would outlive ``pip uninstall`` and leave a ``site-packages/vrdemo/``
that shadows the editable install (see ``vrdemo.reasoner._numba_cache``).

The first tests check, in this install and in seconds, where numba's cache
goes, and that every module that imports numba sets the folder first.

The pytest half of the second command is not run here: it would run this
test again, in itself. Installs come from pip's shared download cache; each
order takes a few minutes, and the two are separate tests so that
pytest-xdist runs them side by side.
"""
from __future__ import annotations

import os
import re
import shutil
import subprocess
import sys
import time
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
CACHE_FILES = ("*.nbi", "*.nbc")
PIP_TIMEOUT = 1800                           # a loaded machine, and the dependencies are large wheels
RUN_TIMEOUT = 900
#: added to the README's pip commands: byte-compiling the dependencies (thousands of files a venv) is
#: half an install's time, and it changes nothing here (pip's uninstall also removes the .pyc files
#: Python writes later for the files it recorded; numba's cache files are what it cannot know of)
PIP = ("pip", "install", "--no-compile")


def _copy_project(dest: Path) -> Path:
    """The project's files (git's tracked ones and the untracked ones it does not ignore) copied to ``dest``."""
    try:
        listed = subprocess.run(["git", "ls-files", "-z", "-co", "--exclude-standard"], cwd=ROOT,
                                capture_output=True, check=True, timeout=120).stdout
        files = [f for f in listed.decode().split("\0") if f]
    except (OSError, subprocess.CalledProcessError):
        files = None                          # not a git checkout: all but what builds and runs leave
    if files is None:
        shutil.copytree(ROOT, dest, ignore=shutil.ignore_patterns(
            ".git", "__pycache__", "*.pyc", "*.egg-info", "build", "dist", ".pytest_cache", "vrdemo-demo"))
        return dest
    for rel in files:
        src = ROOT / rel
        if not src.is_file():                 # a tracked file deleted in the work tree
            continue
        (dest / rel).parent.mkdir(parents=True, exist_ok=True)
        shutil.copy2(src, dest / rel)
    assert (dest / "pyproject.toml").is_file() and (dest / "vrdemo" / "__init__.py").is_file()
    return dest


KERNEL = ("import numpy as np; from vrdemo.reasoner.attributes.kernels import object_axes; "
          "object_axes(np.array([[0.0, 0.0, 0.0, 1.0]])); "
          "from vrdemo.reasoner import _numba_cache; print(_numba_cache.CACHE_DIR)")


def _kernel_run(env: dict, first: str = "") -> Path:
    env = {k: v for k, v in os.environ.items() if k not in ("NUMBA_CACHE_DIR", "XDG_CACHE_HOME")} | env
    done = subprocess.run([sys.executable, "-c", first + KERNEL], env=env, capture_output=True, text=True,
                          timeout=RUN_TIMEOUT)
    assert done.returncode == 0, done.stderr[-3000:]
    assert "no writable folder" not in done.stderr, done.stderr[-3000:]
    return Path(done.stdout.strip())


@pytest.mark.parametrize("first", ["", "import numba; "], ids=["numba-not-imported", "numba-imported-first"])
def test_numba_caches_the_kernels_in_the_user_cache_folder(tmp_path, first):
    # a program that imported numba before vrdemo gets the same folder (numba.config.CACHE_DIR is set too)
    folder = _kernel_run({"XDG_CACHE_HOME": str(tmp_path)}, first)
    assert folder == tmp_path / "vrdemo" / "numba"
    assert [p.name for p in folder.rglob("kernels.object_axes-*.nbi")], sorted(folder.rglob("*"))


def test_the_users_numba_cache_dir_is_kept(tmp_path):
    folder = _kernel_run({"NUMBA_CACHE_DIR": str(tmp_path / "mine"), "XDG_CACHE_HOME": str(tmp_path / "xdg")})
    assert folder == tmp_path / "mine" and list(folder.rglob("kernels.object_axes-*.nbi"))
    assert not (tmp_path / "xdg").exists()


@pytest.mark.skipif(not hasattr(os, "getuid"), reason="the temporary folder's name has the user's id")
def test_an_unwritable_home_falls_back_to_a_folder_of_the_users_own_in_temp(tmp_path):
    # /dev/null is a file: nothing can be made under it, not even by root
    folder = _kernel_run({"HOME": "/dev/null/home", "XDG_CACHE_HOME": "", "TMPDIR": str(tmp_path)})
    assert folder == tmp_path / f"vrdemo-numba-{os.getuid()}"
    assert (folder.stat().st_mode & 0o777) == 0o700 and list(folder.rglob("kernels.object_axes-*.nbi"))


def test_every_module_that_imports_numba_sets_its_cache_folder_first():
    # numba picks a function's cache folder when the function is decorated, i.e. when its module runs
    found = {}
    for folder in ("reasoner", "sim", "vrdemo", "rules", "ontology"):
        for src in sorted((ROOT / folder).rglob("*.py")):
            lines = src.read_text().splitlines()
            uses = [i for i, line in enumerate(lines) if re.match(r"\s*(from numba[\s.]|import numba\b)", line)]
            if uses and src.name != "_numba_cache.py":
                sets = [i for i, line in enumerate(lines) if re.match(r"from \.+ import _numba_cache\b", line)]
                found[str(src.relative_to(ROOT))] = bool(sets) and sets[0] < uses[0]
    assert "reasoner/attributes/kernels.py" in found
    assert all(found.values()), [name for name, ok in found.items() if not ok]


class Venv:
    """A fresh venv, and the project copy whose folder the README's commands run in."""

    def __init__(self, tmp: Path):
        self.path = tmp / "venv"
        made = subprocess.run([sys.executable, "-m", "venv", str(self.path)], capture_output=True, text=True,
                              timeout=600)
        if made.returncode != 0:
            pytest.skip(f"python3 -m venv is unavailable here: {(made.stderr or made.stdout).strip()[-500:]}")
        self.bin = self.path / ("Scripts" if os.name == "nt" else "bin")
        self.project = _copy_project(tmp / "project")
        #: numba's cache for the vrdemo commands: a user cache folder of this test's own
        self.user_cache = tmp / "user-cache"
        env = {k: v for k, v in os.environ.items()
               if k not in ("PYTHONPATH", "PYTHONHOME", "VIRTUAL_ENV", "NUMBA_CACHE_DIR")}
        env["PATH"] = str(self.bin) + os.pathsep + env.get("PATH", "")   # as an activated venv has it
        self.env = env
        self.vrdemo_env = dict(env, XDG_CACHE_HOME=str(self.user_cache))   # pip keeps its own cache
        self.log: list[str] = []

    def run(self, *args: str, env=None, timeout=RUN_TIMEOUT) -> subprocess.CompletedProcess:
        start = time.monotonic()
        done = subprocess.run([str(self.bin / args[0]), *args[1:]], cwd=self.project, env=env or self.env,
                              capture_output=True, text=True, timeout=timeout)
        self.log.append(f"$ {' '.join(args)}  -> exit {done.returncode} in {time.monotonic() - start:.0f} s")
        return done

    def ok(self, *args: str, **kw) -> str:
        done = self.run(*args, **kw)
        assert done.returncode == 0, (f"`{' '.join(args)}` exited {done.returncode}\n"
                                      + "\n".join(self.log) + "\n--- stdout\n" + done.stdout[-4000:]
                                      + "\n--- stderr\n" + done.stderr[-4000:])
        return done.stdout

    def vrdemo(self, *args: str) -> str:
        return self.ok("vrdemo", *args, env=self.vrdemo_env)

    def site_packages(self) -> Path:
        out = self.ok("python", "-c", "import sysconfig; print(sysconfig.get_paths()['purelib'])")
        return Path(out.strip())

    # the README's two commands (the second without its pytest half, see the module's docstring)
    def install_and_demo(self):
        self.ok(*PIP, ".", timeout=PIP_TIMEOUT)
        out = self.vrdemo("demo")
        assert "robot: succeeded" in out, out[-3000:]
        assert (self.project / "vrdemo-demo" / "plan.json").is_file()

    def install_editable(self):
        self.ok(*PIP, "-e", ".[test]", timeout=PIP_TIMEOUT)


def _cache_files(folder: Path) -> list[Path]:
    return sorted(p for pattern in CACHE_FILES for p in folder.rglob(pattern)) if folder.exists() else []


def _subcommands(help_text: str) -> list[str]:
    """The subcommands ``vrdemo --help`` lists: its names indented by four spaces (argparse's layout)."""
    section = help_text.split("positional arguments:", 1)[1].split("\noptions:", 1)[0]
    return re.findall(r"^    ([a-z][\w-]*)(?=\s|$)", section, flags=re.M)


def _every_command_runs(venv: Venv):
    out = venv.vrdemo("--help")
    subs = _subcommands(out)
    assert {"demo", "reason", "execute"} <= set(subs), out
    for sub in subs:
        assert f"vrdemo {sub}" in venv.vrdemo(sub, "--help")
    out = venv.vrdemo("reason", "--example", "truss_p1")
    assert "PinInHole" in out and "Release" in out, out[-3000:]      # the activities of the recording


def _no_cache_in_the_install(venv: Venv):
    package = venv.site_packages() / "vrdemo"
    assert not _cache_files(package), f"numba cache files in the installed package: {_cache_files(package)[:5]}"
    assert not _cache_files(venv.project), f"numba cache files in the project: {_cache_files(venv.project)[:5]}"
    # they went to the user cache folder instead
    assert _cache_files(venv.user_cache / "vrdemo" / "numba")


@pytest.fixture
def venv(tmp_path):
    made = Venv(tmp_path)
    yield made
    print("\n".join(made.log))                    # what ran, and how long it took (shown with -s or -rP)
    shutil.rmtree(tmp_path, ignore_errors=True)   # a venv with the dependencies is over 1 GB


@pytest.mark.install
def test_regular_install_and_demo_then_editable_install(venv):
    venv.install_and_demo()
    venv.install_editable()
    _every_command_runs(venv)
    # the regular install is gone whole: nothing of it is left to shadow the editable one
    left = venv.site_packages() / "vrdemo"
    assert not left.exists(), f"left of the regular install: {sorted(left.rglob('*'))[:5]}"
    _no_cache_in_the_install(venv)


@pytest.mark.install
def test_editable_install_then_regular_install_and_demo(venv):
    venv.install_editable()
    venv.install_and_demo()
    assert (venv.site_packages() / "vrdemo" / "__init__.py").is_file()
    _every_command_runs(venv)
    _no_cache_in_the_install(venv)
