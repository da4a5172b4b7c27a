"""Shared fixtures: the repository, the `sroc` command-line binary (the Rust results the bindings
are compared with), and random states."""
import json
import os
import subprocess
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[3]
UR5 = ROOT / "robots" / "ur5_robot.urdf"


@pytest.fixture(scope="session")
def root():
    return ROOT


@pytest.fixture(scope="session")
def sroc_bin():
    """The release binary built by `cargo build --release` (or $SROC_BIN)."""
    path = Path(os.environ.get("SROC_BIN", ROOT / "target" / "release" / "sroc"))
    if not path.is_file():
        pytest.fail(f"{path}: no sroc binary; run `cargo build --release -p sroc-cli` first (or set SROC_BIN)")
    return path


@pytest.fixture(scope="session")
def cli(sroc_bin):
    """Runs `sroc ARGS --json` and returns the parsed output."""

    def run(*args):
        out = subprocess.run([str(sroc_bin), *map(str, args), "--json"], capture_output=True, text=True, check=True)
        return json.loads(out.stdout)

    return run


def states(n, count, seed):
    """`count` random (q, qd, qdd, tau) with q in [-3, 3], qd in [-2, 2], qdd in [-5, 5], tau in [-20, 20]."""
    rng = np.random.default_rng(seed)
    return [(rng.uniform(-3, 3, n), rng.uniform(-2, 2, n), rng.uniform(-5, 5, n), rng.uniform(-20, 20, n)) for _ in range(count)]


def close(a, b, tol):
    """|a - b| <= tol * max(1, max|b|) elementwise (a scale-aware absolute test)."""
    a, b = np.asarray(a, float), np.asarray(b, float)
    assert a.shape == b.shape, (a.shape, b.shape)
    err = np.max(np.abs(a - b)) if a.size else 0.0
    assert err <= tol * max(1.0, np.max(np.abs(b)) if b.size else 1.0), f"max |a - b| = {err:.3e}"
    return err
