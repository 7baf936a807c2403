"""Shared fixtures: the gaitlab CLI binary (for the bindings-vs-CLI checks) and the SPEJBL plan."""

import os
import pathlib
import shutil
import subprocess

import pytest

import gaitlab

ROOT = pathlib.Path(__file__).resolve().parents[2]


def cli_binary():
    """The CLI the bindings are compared with: $GAITLAB_BIN, else the workspace's release build."""
    b = os.environ.get("GAITLAB_BIN")
    if b:
        return pathlib.Path(b)
    p = ROOT / "target" / "release" / "gaitlab"
    if p.exists():
        return p
    found = shutil.which("gaitlab")
    if found:
        return pathlib.Path(found)
    pytest.fail("no gaitlab binary: build it (cargo build --release) or set GAITLAB_BIN")


@pytest.fixture(scope="session")
def cli():
    exe = cli_binary()

    def run(*args, check=True, **kw):
        r = subprocess.run([str(exe), "-q", *map(str, args)], capture_output=True, text=True, **kw)
        if check and r.returncode != 0:
            raise AssertionError(f"gaitlab {' '.join(map(str, args))}: exit {r.returncode}\n{r.stderr}")
        return r

    return run


@pytest.fixture(scope="session")
def robot():
    return gaitlab.Robot.spejbl()


@pytest.fixture(scope="session")
def plan(robot):
    """The default SPEJBL plan (T_s = 0.58 s, full constraint set): what `gaitlab optimize` plans."""
    return gaitlab.optimize(robot)
