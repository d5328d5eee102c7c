"""Finds the built module (build/python, or VP_PYTHON_DIR) and the vertiport binary; tests
skip with a clear reason when the module was not built."""

import os
import sys

import pytest

ROOT = os.path.abspath(os.path.join(os.path.dirname(__file__), "..", ".."))
PYTHON_DIR = os.environ.get("VP_PYTHON_DIR", os.path.join(ROOT, "build", "python"))
BINARY = os.environ.get("VP_VERTIPORT_BIN", os.path.join(ROOT, "build", "apps", "vertiport"))
PAPER = os.path.join(ROOT, "data", "scenarios", "paper.yaml")
sys.path.insert(0, PYTHON_DIR)


def load_vertiport():
    try:
        import vertiport
    except ImportError as e:
        pytest.skip(f"vertiport Python module not built in {PYTHON_DIR} "
                    f"(pybind11-dev missing at configure time?): {e}", allow_module_level=True)
    return vertiport
