"""Imports this build's toho module ($TOHO_PYTHON_DIR, which ctest sets, else build/python) and
puts python/ (the PyTorch reference) on sys.path. Without the module the run stops with exit
code 77, which ctest reports as skipped."""
import os
import subprocess
import sys

import pytest

REPO_DIR = os.path.abspath(os.path.join(os.path.dirname(__file__), "..", "..", ".."))
PYTHON_DIR = os.path.join(REPO_DIR, "python")
FIXTURES_DIR = os.path.join(REPO_DIR, "tests", "fixtures")
MODULE_DIR = os.environ.get("TOHO_PYTHON_DIR", os.path.join(REPO_DIR, "build", "python"))

for path in (MODULE_DIR, PYTHON_DIR):
    if path not in sys.path:
        sys.path.insert(0, path)


def pytest_configure(config):
    try:
        import toho
    except ImportError as e:
        pytest.exit(f"SKIPPED: the toho module is not built in {MODULE_DIR} ({e}); build the toho_python target "
                    "(TOHO_BUILD_PYTHON=ON)", returncode=77)
    # Not another (installed) module in this build's place.
    if not os.path.abspath(toho.__file__).startswith(os.path.abspath(MODULE_DIR) + os.sep):
        pytest.exit(f"SKIPPED: the toho module is not built in {MODULE_DIR} (found {toho.__file__})", returncode=77)


@pytest.fixture(scope="session")
def toho_cli():
    """The toho CLI of this build ($TOHO_BINARY, which ctest sets, else build/toho)."""
    path = os.environ.get("TOHO_BINARY", os.path.join(REPO_DIR, "build", "toho"))
    if not (os.path.isfile(path) and os.access(path, os.X_OK)):
        pytest.skip(f"no toho CLI at {path}")
    return path


@pytest.fixture(scope="session")
def cpu_generator():
    import toho
    return toho.Generator(backend="cpu")


def run(cmd, **kw):
    r = subprocess.run(cmd, capture_output=True, text=True, timeout=600, **kw)
    assert r.returncode == 0, f"{' '.join(cmd)}: {r.stderr}"
    return r
