"""Shared fixtures: the CLI (build/formpursuit or $FORMPURSUIT_BINARY), the scenarios, and
readers of the CLI's CSV (shortest round-trip values read back exactly by float())."""

import os
import pathlib
import subprocess

import numpy as np
import pytest

import formpursuit as fp

ROOT = pathlib.Path(__file__).resolve().parents[2]


@pytest.fixture(scope="session")
def cli():
    """Runs the CLI; returns its standard output (bytes). Fails on a non-zero exit."""
    binary = os.environ.get("FORMPURSUIT_BINARY", str(ROOT / "build" / "formpursuit"))
    if not os.path.exists(binary):
        pytest.fail(f"the CLI was not found at {binary} (build it, or set FORMPURSUIT_BINARY)")

    def run(*args, check=True):
        r = subprocess.run([binary, *map(str, args)], stdout=subprocess.PIPE, stderr=subprocess.PIPE)
        if check and r.returncode != 0:
            raise AssertionError(f"formpursuit {' '.join(map(str, args))}: exit {r.returncode}: {r.stderr.decode()}")
        return r.stdout if check else r
    return run


@pytest.fixture(scope="session")
def paper():
    return fp.Scenario.paper()


@pytest.fixture(scope="session")
def paper_file():
    return ROOT / "data" / "scenarios" / "paper-sec4.json"


@pytest.fixture(scope="session")
def swarm(tmp_path_factory):
    """A generated swarm of 12 drones, 2 seers, and its file."""
    path = tmp_path_factory.mktemp("swarm") / "swarm-12.json"
    s = fp.generate(12, 2, seed=7, out=path)
    return s, path


def read_csv(path):
    """(columns, values) of a CSV file of the CLI, every field read with float()."""
    lines = pathlib.Path(path).read_text().splitlines()
    columns = lines[0].split(",")
    values = np.array([[float(x) for x in line.split(",")] for line in lines[1:]], dtype=np.float64)
    return columns, values.reshape(len(lines) - 1, len(columns))


def same(a, b):
    """Bit for bit: equal shapes and equal values, nan where nan (np.array_equal(equal_nan))."""
    a, b = np.asarray(a), np.asarray(b)
    return a.shape == b.shape and np.array_equal(a, b, equal_nan=True)
