"""Puts python/ on sys.path and says which optional modules are importable."""
import importlib.util
import os
import sys

PYTHON_DIR = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
REPO_DIR = os.path.dirname(PYTHON_DIR)
FIXTURES_DIR = os.path.join(REPO_DIR, "tests", "fixtures")
if PYTHON_DIR not in sys.path:
    sys.path.insert(0, PYTHON_DIR)

HAVE_NUMPY = importlib.util.find_spec("numpy") is not None
HAVE_TORCH = HAVE_NUMPY and importlib.util.find_spec("torch") is not None


def toho_binary(command="body"):
    """The toho CLI the tests drive: $TOHO_BINARY (ctest sets it), else build/toho, else
    build-me/toho, the first whose `toho COMMAND --help` works (an older build may lack it);
    None when there is none."""
    import subprocess
    candidates = [os.environ.get("TOHO_BINARY"), os.path.join(REPO_DIR, "build", "toho"),
                  os.path.join(REPO_DIR, "build-me", "toho")]
    for path in candidates:
        if path and os.path.isfile(path) and os.access(path, os.X_OK):
            if subprocess.run([path, command, "--help"], capture_output=True, timeout=60).returncode == 0:
                return path
    return None
