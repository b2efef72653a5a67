"""Fixtures of the tomp Python tests.

The Rust side of every comparison is the `tomp` CLI of the same checkout: `TOMP_CLI` names the
binary (`.ci/run` builds it with `cargo build --release -p tomp-cli`); without it the tests use
`target/release/tomp` or build it.

The learned model: the session fixture `demo` runs `tomp demo --quiet --test-queries 8` into a
temporary folder (about 12 s on an idle 2-core machine: 675 optimal solves on the embedded
IRB 1100 fixture, DMP3 encoding, sparse-GP fit, an 8-query evaluation). It leaves `model.tomp`
(the demo model) and `eval.json`, whose fresh test queries (random poses in the demo's boxes,
never trained on) the tests plan. Nothing binary is committed. `TOMP_TEST_DEMO=DIR` reuses a
folder made by an earlier `tomp demo --out DIR`.
"""

from __future__ import annotations

import json
import os
import shutil
import subprocess
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[3]
URDF = ROOT / "fixtures" / "robots" / "irb1100_4_058.urdf"


def _cli() -> Path:
    env = os.environ.get("TOMP_CLI")
    if env:
        return Path(env)
    path = ROOT / "target" / "release" / "tomp"
    if not path.exists():
        subprocess.run(
            ["cargo", "build", "--release", "-p", "tomp-cli"], cwd=ROOT, check=True
        )
    return path


@pytest.fixture(scope="session")
def cli() -> Path:
    """Path of the `tomp` binary."""
    return _cli()


@pytest.fixture(scope="session")
def urdf() -> Path:
    """The embedded ABB IRB 1100 URDF."""
    return URDF


@pytest.fixture(scope="session")
def demo(cli: Path, tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A folder with the demo's `model.tomp` and `eval.json` (see the module docs)."""
    reuse = os.environ.get("TOMP_TEST_DEMO")
    if reuse:
        return Path(reuse)
    out = tmp_path_factory.mktemp("demo")
    subprocess.run(
        [str(cli), "demo", "--quiet", "--test-queries", "8", "--out", str(out)],
        check=True,
        stdout=subprocess.DEVNULL,
    )
    # The dataset and plots are not needed; keep the temporary folder small.
    shutil.rmtree(out / "dataset", ignore_errors=True)
    return out


@pytest.fixture(scope="session")
def model_path(demo: Path) -> Path:
    """The demo model file."""
    return demo / "model.tomp"


@pytest.fixture(scope="session")
def queries(demo: Path) -> np.ndarray:
    """The demo evaluation's test queries, rows x = (q_start, q_goal, payload), shape (N, 13)."""
    ev = json.loads((demo / "eval.json").read_text())
    return np.array([q["x"] for q in ev["queries"]], dtype=float)


@pytest.fixture(scope="session")
def planner(model_path: Path):
    """The demo model's planner."""
    import tomp

    return tomp.Planner.load(model_path)


def split(x: np.ndarray, dof: int = 6):
    """(q_start, q_goal, payload) of a query row."""
    return x[:dof], x[dof : 2 * dof], float(x[2 * dof])


def csv_list(v) -> str:
    """A vector as the CLI's comma-separated list, exactly (repr round-trips an f64)."""
    return ",".join(repr(float(x)) for x in v)


def tomp_plan(cli, model_path, x, out, *extra) -> None:
    """`tomp plan` of query row x into the file `out`, with `extra` arguments."""
    qs, qg, m = split(x)
    args = [str(cli), "plan", "--model", str(model_path), "--q-start", csv_list(qs)]
    args += ["--q-goal", csv_list(qg), "--payload-mass", repr(m), "--out", str(out), *extra]
    subprocess.run(args, check=True, stdout=subprocess.DEVNULL)
