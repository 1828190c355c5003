"""Fixtures of the sweep tests: one small grid of geometries, its serial sweep (the reference), the CSV keys."""

from __future__ import annotations

from dataclasses import dataclass, field

import pytest

from vsmlab.sweeps import read_sweep_csv, sweep


@dataclass(frozen=True)
class SweepGrid:
    """Two designs over 2 x 2 geometries at a coarse resolution: 48 rows."""

    designs: tuple = ("3R^RR", "R^R^R+R^RR")
    kw: dict = field(default_factory=lambda: dict(r=[0.4, 0.5], l=[0.25, 0.3], resolution=21))


@pytest.fixture(scope="session")
def grid() -> SweepGrid:
    return SweepGrid()


@pytest.fixture(scope="session")
def serial(grid):
    """The grid swept in this process: the reference every other way of sweeping must equal."""
    return sweep(list(grid.designs), scheduler="serial", **grid.kw)


@pytest.fixture(scope="session")
def csv_keys():
    """``csv_keys(path)``: the keys of the rows of a sweep CSV file, in file order."""

    def keys(path):
        rows, _ = read_sweep_csv(path)
        return [r.key for r in rows]

    return keys
