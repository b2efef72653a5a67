"""Plans a ROS 2 controller takes: the FollowJointTrajectory goal of `tomp plan --out traj.yaml`
read back with PyYAML (the parser `ros2 action send_goal` uses) into the real ROS 2 message
types (rosbags' Humble type store, serialised to CDR and back), against the plan's resampled
samples and `Trajectory.to_follow_joint_trajectory()`."""

from __future__ import annotations


import numpy as np
import pytest
import yaml
from conftest import split, tomp_plan
from rosbags.typesys import Stores, get_typestore

RATE = 250.0
STORE = get_typestore(Stores.ROS2_HUMBLE)
JointTrajectory = STORE.types["trajectory_msgs/msg/JointTrajectory"]
JointTrajectoryPoint = STORE.types["trajectory_msgs/msg/JointTrajectoryPoint"]
Duration = STORE.types["builtin_interfaces/msg/Duration"]
Header = STORE.types["std_msgs/msg/Header"]
Time = STORE.types["builtin_interfaces/msg/Time"]


def cli_goal(cli, model_path, x, tmp_path, *extra) -> tuple[str, dict]:
    """The text and the PyYAML reading of `tomp plan --rate 250 --out traj.yaml` for query x."""
    out = tmp_path / "traj.yaml"
    tomp_plan(cli, model_path, x, out, "--rate", repr(RATE), *extra)
    text = out.read_text()
    return text, yaml.safe_load(text)


def as_message(goal: dict):
    """The goal's trajectory as a trajectory_msgs/msg/JointTrajectory, through CDR and back."""
    tr = goal["trajectory"]
    f64 = lambda v: np.array(v, dtype=np.float64)  # noqa: E731
    msg = JointTrajectory(
        header=Header(stamp=Time(sec=0, nanosec=0), frame_id=""),
        joint_names=list(tr["joint_names"]),
        points=[
            JointTrajectoryPoint(
                positions=f64(p["positions"]),
                velocities=f64(p["velocities"]),
                accelerations=f64(p["accelerations"]),
                effort=f64(p["effort"]),
                time_from_start=Duration(
                    sec=p["time_from_start"]["sec"], nanosec=p["time_from_start"]["nanosec"]
                ),
            )
            for p in tr["points"]
        ],
    )
    raw = STORE.serialize_cdr(msg, JointTrajectory.__msgtype__)
    return STORE.deserialize_cdr(raw, JointTrajectory.__msgtype__)


@pytest.mark.parametrize("i", [0, 5])
def test_the_cli_goal_is_a_joint_trajectory_of_the_resampled_plan(
    planner, queries, cli, model_path, tmp_path, i
):
    x = queries[i]
    _, goal = cli_goal(cli, model_path, x, tmp_path)
    assert list(goal) == ["trajectory"]
    msg = as_message(goal)
    tr = planner.plan(*split(x)).trajectory.resample(RATE)
    dof = planner.dof
    assert msg.joint_names == planner.robot().joint_names == tr.joint_names
    assert len(msg.joint_names) == dof
    assert len(msg.points) == len(tr) > 2
    ns = [p.time_from_start.sec * 10**9 + p.time_from_start.nanosec for p in msg.points]
    assert all(0 <= p.time_from_start.nanosec < 10**9 for p in msg.points)
    assert all(b > a for a, b in zip(ns, ns[1:]))
    assert ns[0] == 0 and ns[1] == round(1e9 / RATE)
    last = len(msg.points) - 1
    for k, p in enumerate(msg.points):
        assert len(p.positions) == len(p.velocities) == len(p.accelerations) == dof
        assert len(p.effort) == 0
        # Times to the nanosecond, values to 1e-12 (they are the very same numbers: the
        # YAML floats read back exactly).
        assert abs(ns[k] - tr.times[k] * 1e9) <= 0.5 + 1e-6
        np.testing.assert_allclose(p.positions, tr.q[k], rtol=0, atol=1e-12)
        if k < last:
            np.testing.assert_allclose(p.velocities, tr.qd[k], rtol=0, atol=1e-12)
            np.testing.assert_allclose(p.accelerations, tr.qdd[k], rtol=0, atol=1e-12)
    # The last point is at rest exactly; the plan ends at rest within its tolerances
    # (1e-4 rad of the goal, 1e-3 rad/s; typically 1e-12 or less).
    end = msg.points[last]
    assert np.array_equal(end.velocities, np.zeros(dof))
    assert np.array_equal(end.accelerations, np.zeros(dof))
    assert np.max(np.abs(tr.qd[last])) <= 1e-3 and np.max(np.abs(tr.qdd[last])) <= 1e-2
    assert np.max(np.abs(end.positions - split(x)[1])) <= 1e-4
    # The Python conversion is the same goal, number for number.
    assert tr.to_follow_joint_trajectory() == goal


def test_with_effort_carries_the_checked_torque(planner, queries, cli, model_path, tmp_path):
    x = queries[2]
    _, goal = cli_goal(cli, model_path, x, tmp_path, "--with-effort")
    msg = as_message(goal)
    tr = planner.plan(*split(x)).trajectory.resample(RATE)
    for k, p in enumerate(msg.points):
        np.testing.assert_allclose(p.effort, tr.tau[k], rtol=0, atol=1e-12)
    assert tr.to_follow_joint_trajectory(with_effort=True) == goal
    assert all(p["effort"] == [] for p in tr.to_follow_joint_trajectory()["trajectory"]["points"])


def test_resample_keeps_the_plan_and_checks_the_rate(planner, queries):
    out = planner.plan(*split(queries[1]))
    tr = out.trajectory
    same = tr.resample(1.0 / tr.dt)
    assert len(same) == len(tr) and same.dt == pytest.approx(tr.dt, rel=1e-15)
    np.testing.assert_allclose(same.times, tr.times, rtol=0, atol=1e-12)
    np.testing.assert_allclose(same.q, tr.q, rtol=0, atol=1e-12)
    np.testing.assert_allclose(same.tau, tr.tau, rtol=1e-8, atol=1e-8)
    fast = tr.resample(1000.0)
    assert fast.duration == tr.duration
    assert len(fast) == int(np.ceil(tr.duration * 1000.0 - 1e-9)) + 1
    assert np.all(np.diff(fast.times) > 0)
    assert fast.joint_names == tr.joint_names
    # A resampled trajectory resamples again and converts like any other.
    assert len(fast.resample(RATE)) == len(tr.resample(RATE))
    points = tr.to_follow_joint_trajectory()["trajectory"]["points"]
    assert len(points) == len(tr)
    for bad in [0.0, -250.0, float("nan"), float("inf"), 2e5]:
        with pytest.raises(ValueError, match="rate_hz"):
            tr.resample(bad)
