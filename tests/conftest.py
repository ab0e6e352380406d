"""Shared fixtures. ``tests/reference`` holds independent computations
(exact rooted trees, a 40-digit stepper) that the tests compare rkarm against."""

from __future__ import annotations

import os
import shutil
import subprocess
import time
from collections.abc import Callable
from pathlib import Path

import numpy as np
import pytest

REPO = Path(__file__).resolve().parent.parent
METHOD_FILES = sorted((REPO / "methods").glob("*.toml"))
PRINTED_FILES = sorted((REPO / "methods" / "printed").glob("*.toml"))


def debian_tool(package: str, find: Callable[[], str | None], needed_by: str) -> str:
    """The path of a program from Debian's ``package``, installed with apt-get (as root) when ``find`` does not
    find it; a test that needs it fails (never skips) where it cannot be installed."""
    exe = find()
    if exe:
        return exe
    apt = shutil.which("apt-get")
    if apt is None or os.geteuid() != 0:
        pytest.fail(
            f"{package} not found and cannot be installed here (needs apt-get as root): install Debian's "
            f"`{package}` package (apt-get install -y {package}) to run {needed_by}"
        )
    t0 = time.perf_counter()
    env = dict(os.environ, DEBIAN_FRONTEND="noninteractive")
    cmd = [apt, "install", "-y", "--no-install-recommends", package]
    proc = subprocess.run(cmd, capture_output=True, text=True, env=env)
    if proc.returncode != 0:
        # the package lists may be stale: refresh once and retry
        subprocess.run([apt, "update"], capture_output=True, text=True, env=env)
        proc = subprocess.run(cmd, capture_output=True, text=True, env=env)
    exe = find()
    if proc.returncode != 0 or exe is None:
        pytest.fail(f"apt-get install {package} failed (rc {proc.returncode}):\n{proc.stderr[-2000:]}")
    print(f"\n[tests] installed {package} with apt-get in {time.perf_counter() - t0:.1f} s")
    return exe


@pytest.fixture
def repo() -> Path:
    return REPO


def jacobi_rhs(m: float):
    """The Jacobi elliptic functions (sn, cn, dn) solve y1' = y2 y3,
    y2' = -y1 y3, y3' = -m y1 y2 with y(0) = (0, 1, 1): a nonlinear
    autonomous system with a known solution (scipy.special.ellipj)."""

    def f(t, y):
        return np.array([y[1] * y[2], -y[0] * y[2], -m * y[0] * y[1]])

    return f
