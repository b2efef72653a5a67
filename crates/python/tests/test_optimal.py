"""tomp.optimal against the Rust optimal planner (the `tomp optimal --json` CLI)."""

from __future__ import annotations

import json
import subprocess

import numpy as np
import pytest
import tomp
from conftest import csv_list, split


def test_optimal_is_identical_to_the_rust_cli(urdf, cli, queries):
    qs, qg, m = split(queries[0])
    res = subprocess.run(
        [str(cli), "optimal", "--urdf", str(urdf), "--q-start", csv_list(qs), "--q-goal",
         csv_list(qg), "--payload-mass", repr(m), "--torque-scale", "0.97", "--json"],
        capture_output=True, text=True, check=True,
    )
    rust = json.loads(res.stdout)
    robot = tomp.Robot.from_urdf(urdf)
    out = tomp.optimal(robot, qs, qg, payload=m, settings={"torque_scale": 0.97})
    assert out.status == rust["status"].lower().replace("maxiterations", "max_iterations") == "solved"
    assert out.solved and out.check_passed
    assert out.duration == rust["duration"]
    assert out.iterations == rust["iterations"]
    assert out.peak_torque_utilization == rust["peak_torque_utilization"]
    s = rust["samples"]
    assert np.array_equal(out.times, np.array(s["t"]))
    for name in ["q", "qd", "qdd", "tau"]:
        assert np.array_equal(getattr(out, name), np.array(s[name])), name
    assert out.settings["torque_scale"] == 0.97
    # The exact solution at the sample times is the samples.
    q, qd, _ = out.at_time(out.times)
    np.testing.assert_allclose(q, out.q, rtol=0, atol=1e-12)
    np.testing.assert_allclose(qd, out.qd, rtol=0, atol=1e-12)
    # The robot given is not changed (the payload is set on a copy).
    assert robot.payload.mass == 0.0


def test_optimal_errors(urdf, queries):
    robot = tomp.Robot.from_urdf(urdf)
    qs, qg, m = split(queries[0])
    with pytest.raises(ValueError, match="q_start has 5 entries, expected 6"):
        tomp.optimal(robot, qs[:5], qg)
    with pytest.raises(ValueError, match="not finite"):
        tomp.optimal(robot, qs, np.full(6, np.nan))
    far = qs.copy()
    far[1] = 50.0
    with pytest.raises(ValueError, match="outside its limits"):
        tomp.optimal(robot, far, qg)
    with pytest.raises(ValueError, match="unknown setting `torque_scal`"):
        tomp.optimal(robot, qs, qg, settings={"torque_scal": 0.9})
    with pytest.raises(ValueError, match="torque_scale"):
        tomp.optimal(robot, qs, qg, settings={"torque_scale": 1.5})
    with pytest.raises(ValueError, match="intervals"):
        tomp.optimal(robot, qs, qg, settings={"intervals": 2.5})
    with pytest.raises(ValueError, match="dt"):
        tomp.optimal(robot, qs, qg, dt=0.0)
    with pytest.raises(ValueError, match="mass"):
        tomp.optimal(robot, qs, qg, payload=-2.0)


def test_optimal_presets_match_the_cli(urdf, cli, queries):
    qs, qg, m = split(queries[1])
    robot = tomp.Robot.from_urdf(urdf)
    for preset, intervals in [("fast", 32), ("accurate", 80)]:
        res = subprocess.run(
            [str(cli), "optimal", "--urdf", str(urdf), "--q-start", csv_list(qs), "--q-goal",
             csv_list(qg), "--payload-mass", repr(m), "--preset", preset, "--json"],
            capture_output=True, text=True, check=True,
        )
        rust = json.loads(res.stdout)
        assert rust["settings"]["preset"] == preset
        assert rust["settings"]["intervals"] == intervals
        out = tomp.optimal(robot, qs, qg, payload=m, preset=preset)
        assert out.settings["intervals"] == intervals
        assert out.duration == rust["duration"]
    with pytest.raises(ValueError, match="presets are"):
        tomp.optimal(robot, qs, qg, preset="fine")
