"""Shared fixtures: LinuxCNC's rs274 as a test oracle, the repository's paths."""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
import warnings
from pathlib import Path

import pytest
from hypothesis import HealthCheck, settings

REPO = Path(__file__).resolve().parents[1]
LINUXCNC_NCFILES = Path("/usr/share/linuxcnc/ncfiles")


def run_cli(*args: str, timeout: float = 600.0) -> subprocess.CompletedProcess[str]:
    """``python -m contourfeed ARGS`` with this checkout's sources: exit status, stdout, stderr."""
    env = dict(os.environ, PYTHONPATH=str(REPO / "src"))
    return subprocess.run([sys.executable, "-m", "contourfeed", *args], capture_output=True, text=True, env=env,
                          timeout=timeout)

# Property tests are reproducible: the same examples on every run (derandomize), no example
# database, no per-example deadline on a loaded machine, and a failure prints its blob to replay
# it with @reproduce_failure. HYPOTHESIS_PROFILE=dev draws fresh random examples instead.
settings.register_profile(
    "ci",
    derandomize=True,
    database=None,
    deadline=None,
    print_blob=True,
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large],
)
settings.register_profile("dev", parent=settings.get_profile("ci"), derandomize=False)
settings.load_profile(os.environ.get("HYPOTHESIS_PROFILE", "ci"))

# Hypothesis' pytest plugin imports its patch writer when a property fails; that import warns
# (libcst uses the deprecated mypy_extensions.TypedDict), which with warnings as errors turns
# every property failure into an INTERNALERROR without the falsifying example. Import it once
# here, outside the tests, with that one warning silenced.
with warnings.catch_warnings():
    warnings.filterwarnings("ignore", message="mypy_extensions.TypedDict is deprecated", category=DeprecationWarning)
    try:
        import hypothesis.extra._patching  # noqa: F401
    except ImportError:  # libcst not installed: the plugin then skips the patch
        pass


def in_ci() -> bool:
    """True when running under CI (``CI=true``), where missing oracles are failures."""
    return os.environ.get("CI", "").lower() in ("1", "true", "yes")


def require_tool(name: str) -> str:
    """Return the path of an external oracle program; fail under CI, skip elsewhere, if absent."""
    path = shutil.which(name)
    if path is None:
        message = f"{name} not found (install the Debian package linuxcnc-uspace)"
        if in_ci():
            pytest.fail(message)
        pytest.skip(message)
    return path


@pytest.fixture(scope="session")
def rs274() -> str:
    """Path of LinuxCNC's standalone interpreter ``rs274``."""
    return require_tool("rs274")


@pytest.fixture(scope="session")
def linuxcnc_ncfiles() -> Path:
    """LinuxCNC's example programs (installed with linuxcnc-uspace)."""
    if not LINUXCNC_NCFILES.is_dir():
        message = f"{LINUXCNC_NCFILES} missing (install the Debian package linuxcnc-uspace)"
        if in_ci():
            pytest.fail(message)
        pytest.skip(message)
    return LINUXCNC_NCFILES


@pytest.fixture(scope="session")
def repo_root() -> Path:
    """The repository's top folder."""
    return REPO
