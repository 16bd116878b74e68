"""Shared fixtures: the paper robot, the repository root and the `ancf` CLI binary."""

import json
import os
import pathlib
import shutil
import subprocess

import numpy as np
import pytest

import ancf

REPO = pathlib.Path(__file__).resolve().parents[3]


def circle(r=0.02, m=38, centre=(0.08, -0.27)):
    """m + 1 points of a closed circle of radius r, m (the core tests' circle)."""
    a = 2 * np.pi * np.arange(m + 1) / m
    return np.c_[centre[0] + r * np.cos(a), centre[1] + r * np.sin(a)]


@pytest.fixture(scope="session")
def robot():
    return ancf.Robot.paper()


@pytest.fixture(scope="session")
def repo():
    return REPO


@pytest.fixture(scope="session")
def cli():
    """Runs the `ancf` binary (ANCF_BIN, else target/release/ancf) and returns its JSON."""
    path = os.environ.get("ANCF_BIN") or str(REPO / "target" / "release" / "ancf")
    if not (os.path.isfile(path) and os.access(path, os.X_OK)):
        path = shutil.which("ancf")
    if path is None:
        if os.environ.get("ANCF_REQUIRE_CLI"):
            pytest.fail("the ancf binary is required (ANCF_REQUIRE_CLI) but was not found")
        pytest.skip("the ancf binary is not built (cargo build --release -p ancf-cli)")

    def run(*args, ok=True):
        p = subprocess.run([path, *map(str, args)], capture_output=True, text=True, cwd=REPO)
        if ok and p.returncode != 0:
            raise AssertionError(f"ancf {' '.join(map(str, args))} failed: {p.stderr}")
        return p

    def json_of(*args, ok=True):
        return json.loads(run(*args, ok=ok).stdout)

    run.json = json_of
    return run
