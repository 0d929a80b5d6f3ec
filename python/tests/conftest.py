"""Shared helpers of the Python tests: a bed cache of the test's own, small lattice beds
(LAMMPS data files read through ``bed.from``, so no test waits for a deposition), and the
command-line binary to compare against."""

import math
import os
import pathlib
import subprocess
import sys

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[2]


def lattice(path: pathlib.Path, layers: int) -> pathlib.Path:
    """A square lattice of 4.5 mm grains, `layers` high, inside the paper's cylinder, in the
    format `sandbag export-bed` writes (atom_style granular)."""
    pos = [
        (i * 4.6e-3, j * 4.6e-3, 2.25e-3 + k * 4.5e-3)
        for i in range(-8, 9)
        for j in range(-8, 9)
        for k in range(layers)
        if math.hypot(i * 4.6e-3, j * 4.6e-3) < 0.09
    ]
    lo = [min(p[a] for p in pos) - 4.5e-3 for a in range(3)]
    hi = [max(p[a] for p in pos) + 4.5e-3 for a in range(3)]
    s = f"lattice\n\n{len(pos)} atoms\n1 atom types\n\n"
    for a, ax in enumerate("xyz"):
        s += f"{lo[a]:.9e} {hi[a]:.9e} {ax}lo {ax}hi\n"
    s += "\nAtoms # granular\n\n"
    for k, p in enumerate(pos):
        s += f"{k + 1} 1 {4.5e-3:.9e} {2650.0:.6e} {p[0]:.12e} {p[1]:.12e} {p[2]:.12e} 0 0 0\n"
    path.write_text(s)
    return path


@pytest.fixture(autouse=True)
def own_cache(tmp_path, monkeypatch):
    """Every test on a bed cache of its own, in its own working folder."""
    monkeypatch.setenv("SANDBAG_CACHE", str(tmp_path / "cache"))
    monkeypatch.chdir(tmp_path)


@pytest.fixture
def thin(tmp_path):
    """A two-layer lattice bed (578 grains): a run on it takes well under a second."""
    return lattice(tmp_path / "thin.data", 2)


@pytest.fixture
def deep(tmp_path):
    """A twelve-layer lattice bed (3,468 grains): a run on it takes seconds."""
    return lattice(tmp_path / "deep.data", 12)


@pytest.fixture(scope="session")
def cli() -> pathlib.Path:
    """The `sandbag` binary: $SANDBAG_BIN, else the workspace's release build (built here if
    missing)."""
    exe = pathlib.Path(os.environ.get("SANDBAG_BIN", ROOT / "target" / "release" / "sandbag"))
    if not exe.is_file():
        # Said past pytest's capture, with cargo's own progress: a build of minutes must not
        # look like a hung test.
        sys.__stderr__.write(
            f"\nno sandbag binary at {exe}: building it with `cargo build --release -p "
            "sandbag-cli` (a few minutes; set SANDBAG_BIN to a built one to skip this)\n"
        )
        subprocess.run(
            ["cargo", "build", "--release", "-p", "sandbag-cli"], cwd=ROOT, check=True,
            stdout=sys.__stderr__, stderr=sys.__stderr__,
        )
    assert exe.is_file(), f"{exe}: no sandbag binary"
    return exe


def from_bed(path: pathlib.Path) -> dict:
    return {"bed.from": str(path)}
