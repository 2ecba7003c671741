"""Shared fixtures of the Python tests (tests/python, run by ctest: tests/CMakeLists.txt).

They test the module of the build tree: ctest sets PYTHONPATH to <build>/python and
KEYPOSE_PYTHON_BUILD_DIR to it, and the import below refuses any other keypose. Real data is
found like the C++ tests find it (tests/support/test_data.cpp): $KEYPOSE_TEST_DATA, else
../shared/data beside the project root; tests that need it skip visibly when it is absent.
"""

import json
import os
import pathlib
import shlex
import subprocess

import pytest

SOURCE_DIR = pathlib.Path(os.environ.get("KEYPOSE_SOURCE_DIR", pathlib.Path(__file__).resolve().parents[2]))
BUILD_PYTHON_DIR = os.environ.get("KEYPOSE_PYTHON_BUILD_DIR")
CLI = os.environ.get("KEYPOSE_CLI")

import keypose  # noqa: E402  (after the paths: the message below names them)

if BUILD_PYTHON_DIR is not None:
    _here = pathlib.Path(keypose.__file__).resolve().parent
    _want = (pathlib.Path(BUILD_PYTHON_DIR) / "keypose").resolve()
    if _here != _want:
        raise RuntimeError(f"tests/python: imported keypose from {_here}, not the build tree's {_want}")


def shared_data():
    """The shared real data folder, or None when absent."""
    env = os.environ.get("KEYPOSE_TEST_DATA")
    path = pathlib.Path(env) if env else SOURCE_DIR.parent / "shared" / "data"
    return path if path.is_dir() else None


def shared_path(relative):
    """A path inside the shared data; skips the test visibly when it is absent."""
    root = shared_data()
    if root is None or not (root / relative).exists():
        pytest.skip(f"shared test data '{relative}' not found (set KEYPOSE_TEST_DATA or lay out ../shared/data)")
    return root / relative


def run_cli(*args, check=True):
    """Runs the built `keypose` tool; returns the CompletedProcess (text)."""
    if CLI is None:
        pytest.fail("KEYPOSE_CLI is not set: run the Python tests through ctest (make test)")
    proc = subprocess.run([CLI, *map(str, args)], capture_output=True, text=True)
    if check and proc.returncode != 0:
        raise AssertionError(f"keypose {' '.join(map(shlex.quote, map(str, args)))} exited "
                             f"{proc.returncode}: {proc.stderr}")
    return proc


def cli_result(motion, out_dir, *options):
    """result.json of `keypose analyze MOTION --out OUT_DIR OPTIONS`, parsed."""
    run_cli("analyze", motion, "--out", out_dir, "--report", "none", *options)
    with open(pathlib.Path(out_dir) / "result.json", encoding="utf-8") as f:
        return json.load(f)


@pytest.fixture(scope="session")
def demo(tmp_path_factory):
    """The built-in example (20 s), written by the CLI: the dance folder and the demo's folder."""
    out = tmp_path_factory.mktemp("demo")
    run_cli("demo", "--out", out, "--duration-s", 20, "--report", "none")
    return out


@pytest.fixture(scope="session")
def demo_input(demo):
    return demo / "input"


@pytest.fixture(scope="session")
def demo_analysis(demo_input):
    return keypose.analysis(str(demo_input))


def pytest_terminal_summary(terminalreporter):
    # One "SKIPPED: <test>: <reason>" line per skipped test: `make test` greps ^SKIPPED: from
    # ctest's log and shows them, as it does for the other suites.
    for report in terminalreporter.stats.get("skipped", []):
        reason = report.longrepr[2] if isinstance(report.longrepr, tuple) else str(report.longrepr)
        reason = reason.removeprefix("Skipped: ")
        terminalreporter.write_line(f"SKIPPED: python {report.nodeid}: {reason}")


def pytest_configure(config):
    config.addinivalue_line("markers", "shared: needs the shared real data (../shared/data); its own ctest test")
