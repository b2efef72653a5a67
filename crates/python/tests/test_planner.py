"""tomp.Planner against the Rust planner (the `tomp plan` CLI), errors, batches and threads."""

from __future__ import annotations

import json
import subprocess
import threading

import numpy as np
import pytest
import tomp
from conftest import split, tomp_plan


def cli_plan(cli, model_path, x, tmp_path):
    """The CLI's plan of query row x, as its JSON output (the Rust PlanOutput)."""
    out = tmp_path / "plan.json"
    tomp_plan(cli, model_path, x, out)
    return json.loads(out.read_text())


def rows(v, dof=6):
    return np.array(v, dtype=float).reshape(-1, dof)


@pytest.mark.parametrize("i", [0, 3, 7])
def test_plan_is_identical_to_the_rust_cli(planner, queries, cli, model_path, tmp_path, i):
    x = queries[i]
    rust = cli_plan(cli, model_path, x, tmp_path)
    out = planner.plan(*split(x))
    tr = out.trajectory
    # Same model, same query: the very same floating-point numbers.
    assert out.duration == rust["duration"]
    assert out.predicted_duration == rust["predicted_duration"]
    assert out.time_scaling == rust["time_scaling"]
    assert out.peak_torque_utilization == rust["peak_torque_utilization"]
    assert out.peak_torque_joint == rust["peak_torque_joint"]
    assert out.peak_velocity_utilization == rust["peak_velocity_utilization"]
    # The same work record, and one that covers the returned samples.
    assert out.work == rust["work"]
    assert out.work["decodes"] >= 1 and out.work["full_checks"] >= 1
    assert out.work["dynamics_states"] >= len(tr.times)
    rt = rust["trajectory"]
    assert tr.dof == rt["dof"] and tr.dt == rt["dt"]
    assert np.array_equal(tr.times, np.array(rt["times"]))
    for name in ["q", "qd", "qdd", "jerk", "tau"]:
        assert np.array_equal(getattr(tr, name), rows(rt[name])), name
    w = rust["warnings"]
    assert ("high_novelty" in out.warnings) == w["high_novelty"]
    assert ("duration_clamped" in out.warnings) == w["duration_clamped"]
    outside = [s for s in out.warnings if s.startswith("outside_training_range")]
    assert len(outside) == bin(w["outside_training_range"]).count("1")


def test_plan_output_shapes_and_at_time(planner, queries):
    qs, qg, m = split(queries[1])
    out = planner.plan(qs, qg, m)
    tr = out.trajectory
    k = len(tr)
    assert k == tr.times.shape[0] > 2
    for name in ["q", "qd", "qdd", "jerk", "tau"]:
        a = getattr(tr, name)
        assert a.shape == (k, 6) and a.dtype == np.float64
        assert not a.flags.writeable
    assert tr.q is tr.q  # cached, not copied per access
    assert tr.times[0] == 0.0 and tr.times[-1] == out.duration == tr.duration
    np.testing.assert_allclose(tr.q[0], qs, rtol=0, atol=1e-12)
    assert np.max(np.abs(tr.q[-1] - qg)) <= 1e-4  # the planner's end-state tolerance
    # at_time reproduces the samples at the sample times, and interpolates between them.
    q, qd, qdd = tr.at_time(tr.times)
    assert q.shape == (k, 6)
    np.testing.assert_allclose(q, tr.q, rtol=0, atol=1e-12)
    np.testing.assert_allclose(qd, tr.qd, rtol=0, atol=1e-9)
    np.testing.assert_allclose(qdd, tr.qdd, rtol=0, atol=1e-7)
    mid = 0.5 * (tr.times[10] + tr.times[11])
    qm, _, _ = tr.at_time(mid)
    assert qm.shape == (6,)
    lo = np.minimum(tr.q[10], tr.q[11]) - 1e-3
    hi = np.maximum(tr.q[10], tr.q[11]) + 1e-3
    assert np.all((qm >= lo) & (qm <= hi))
    assert out.peak_torque_utilization <= 1.0 + planner.settings["torque_margin"] + 1e-12
    # The reported peak covers the samples and the 1 kHz check between them.
    util = np.max(np.abs(tr.tau) / planner.torque_limits)
    assert util <= out.peak_torque_utilization * (1 + 1e-12)
    assert planner.settings["check_rate_hz"] == 1000.0


def test_primitive_decodes_to_the_trajectory_with_tomp_dmp3(model_path, queries):
    # Uniform time scaling only: the trajectory is then the primitive decoded at that factor
    # (a local slow-down warps the time, which tomp.dmp3.decode does not take).
    uniform = tomp.Planner.load(model_path, settings={"slowdown_ramp": 0.0})
    for x in queries[:20]:
        out = uniform.plan(*split(x))
        assert out.local_slowdown == 1.0 and out.slowdown_segments == []
        dec = tomp.dmp3.decode(
            out.primitive, dt=uniform.dt, tau=out.time_scaling, settings=uniform.dmp_settings
        )
        assert np.array_equal(dec.times, out.trajectory.times)
        np.testing.assert_allclose(dec.q, out.trajectory.q, rtol=0, atol=1e-12)


def test_duration_is_the_prediction_times_the_slow_downs(planner, queries):
    for x in queries[:40]:
        out = planner.plan(*split(x))
        if out.source != "learned":
            continue
        assert out.local_slowdown >= 1.0 and out.time_scaling >= 1.0
        assert (out.local_slowdown > 1.0) == (len(out.slowdown_segments) > 0)
        expect = out.primitive.duration * out.time_scaling * out.local_slowdown
        assert abs(out.duration - expect) <= 1e-9


def test_bad_inputs_raise_value_error_with_the_rust_message(planner, queries):
    qs, qg, m = split(queries[0])
    with pytest.raises(ValueError, match="q_start has length 5, expected 6"):
        planner.plan(qs[:5], qg, m)
    with pytest.raises(ValueError, match=r"q_goal\[2\] is not finite"):
        planner.plan(qs, np.where(np.arange(6) == 2, np.nan, qg), m)
    with pytest.raises(ValueError, match="not finite"):
        planner.plan(qs, qg, float("inf"))
    with pytest.raises(ValueError, match="outside the trained range"):
        planner.plan(qs, qg, -0.5)
    # A payload above the trained range is answered like a joint outside its range: by the
    # optimal fallback, which says why.
    heavy = planner.plan(qs, qg, planner.payload_range[1] + 0.5)
    assert heavy.source == "optimal" and "payload" in heavy.fallback_reason
    far = qs.copy()
    far[0] = 100.0
    with pytest.raises(ValueError, match="outside its limits"):
        planner.plan(far, qg, m)
    with pytest.raises(ValueError, match="1-D"):
        planner.plan(np.stack([qs, qs]), qg, m)
    # A payload off the flange is checked with its own centre of mass: the torques differ.
    off = planner.plan(qs, qg, tomp.Payload(m, com=[0.0, 0.0, 0.1]))
    assert off.source in ("learned", "optimal")
    point = planner.plan(qs, qg, m)
    if off.trajectory.tau.shape == point.trajectory.tau.shape:
        assert np.abs(off.trajectory.tau - point.trajectory.tau).max() > 1e-3
    with pytest.raises(TypeError, match="payload"):
        planner.plan(qs, qg, "two kilograms")
    # A tomp.Payload that is a point mass at the tip is accepted and equals the float.
    a = planner.plan(qs, qg, tomp.Payload(m))
    assert a.duration == planner.plan(qs, qg, m).duration
    assert a.source == "learned" and a.fallback_reason is None
    # Start = goal: one sample at rest.
    rest = planner.plan(qs, qs, m)
    assert rest.source == "at_rest" and rest.duration == 0.0 and rest.trajectory.q.shape == (1, len(qs))


def test_files_raise_os_errors(tmp_path, model_path):
    with pytest.raises(FileNotFoundError, match="missing.tomp"):
        tomp.Planner.load(tmp_path / "missing.tomp")
    data = model_path.read_bytes()
    cut = tmp_path / "truncated.tomp"
    cut.write_bytes(data[: len(data) // 2])
    with pytest.raises(OSError, match="truncated"):
        tomp.Planner.load(cut)
    flipped = bytearray(data)
    flipped[len(data) - 100] ^= 0xFF
    bad = tmp_path / "corrupted.tomp"
    bad.write_bytes(bytes(flipped))
    with pytest.raises(OSError, match="corrupted"):
        tomp.Planner.load(bad)
    junk = tmp_path / "junk.tomp"
    junk.write_bytes(b"this is not a model" * 10)
    with pytest.raises(OSError, match="not a tomp model"):
        tomp.Planner.load(junk)


def test_settings(model_path, queries):
    with pytest.raises(ValueError, match="unknown setting `no_such_field`"):
        tomp.Planner.load(model_path, settings={"no_such_field": 1})
    with pytest.raises(ValueError, match="max_time_scaling"):
        tomp.Planner.load(model_path, settings={"max_time_scaling": 0.5})
    p = tomp.Planner.load(model_path, settings={"torque_margin": 0.0})
    assert p.settings["torque_margin"] == 0.0
    # Without time scaling, torque correction or margin, a query that needs slowing down has no
    # admissible trajectory: PlanningError (a RuntimeError), not a bad trajectory.
    strict = tomp.Planner.load(
        model_path,
        settings={"torque_margin": 0.0, "max_time_scaling": 1.0, "max_torque_correction": 0.0},
    )
    default = tomp.Planner.load(model_path)
    needs = [x for x in queries if default.plan(*split(x)).peak_torque_utilization > 1.0 + 1e-3]
    if not needs:
        pytest.skip("no test query of this demo run exceeds the nominal torque limit")
    with pytest.raises(tomp.PlanningError, match="infeasible"):
        strict.plan(*split(needs[0]))
    assert issubclass(tomp.PlanningError, RuntimeError)


def test_plan_batch_equals_single_plans(planner, queries):
    singles = [planner.plan(*split(x)) for x in queries]
    for batch in [
        planner.plan_batch(queries),
        planner.plan_batch([split(x) for x in queries]),
        planner.plan_batch(
            [{"q_start": a, "q_goal": b, "payload": c} for a, b, c in map(split, queries)]
        ),
        planner.plan_batch(queries, threads=1),
    ]:
        assert len(batch) == len(singles)
        for a, b in zip(batch, singles):
            assert a.duration == b.duration
            assert np.array_equal(a.trajectory.q, b.trajectory.q)
            assert np.array_equal(a.trajectory.tau, b.trajectory.tau)


def test_plan_batch_errors(planner, queries):
    bad = queries[:4].copy()
    bad[2, 0] = np.nan
    with pytest.raises(ValueError, match=r"query 2: q_start\[0\] is not finite"):
        planner.plan_batch(bad)
    got = planner.plan_batch(bad, return_exceptions=True)
    assert isinstance(got[2], ValueError) and "query 2" in str(got[2])
    assert [type(g) for g in got].count(tomp.PlanOutput) == 3
    assert got[3].duration == planner.plan(*split(queries[3])).duration
    with pytest.raises(ValueError, match=r"\(N, 13\)"):
        planner.plan_batch(queries[:, :12])
    with pytest.raises(ValueError, match="queries\\[1\\]"):
        planner.plan_batch([split(queries[0]), (queries[0][:6],)])


def test_plan_batch_from_several_python_threads(planner, queries):
    reference = [o.duration for o in planner.plan_batch(queries)]
    qs, qg, m = split(queries[0])
    single = planner.plan(qs, qg, m).duration
    results: dict[int, list[float]] = {}
    errors: list[BaseException] = []

    def work(k: int):
        try:
            got = []
            for _ in range(3):
                got.append([o.duration for o in planner.plan_batch(queries)])
                assert planner.plan(qs, qg, m).duration == single
            results[k] = got
        except BaseException as e:  # reported below, in the main thread
            errors.append(e)

    threads = [threading.Thread(target=work, args=(k,)) for k in range(4)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert not errors, errors
    assert sorted(results) == [0, 1, 2, 3]
    for got in results.values():
        for durations in got:
            assert durations == reference


def test_planner_properties(planner):
    assert planner.dof == 6
    assert planner.robot_name == "irb1100_4_058"
    assert planner.training_queries > 0
    lo, hi = planner.payload_range
    assert 0.0 <= lo < hi
    assert planner.input_min.shape == planner.input_max.shape == (13,)
    r = planner.robot()
    assert isinstance(r, tomp.Robot) and r.nv == 6
    assert "torque_margin" in planner.settings and "n_basis" in planner.dmp_settings


def test_held_joint_is_a_constant_with_its_tolerance(planner, queries, cli, model_path):
    # The demo cell holds axis 4 (tool vertical): a constant of the model, and a start read
    # with an encoder's noise on it is still planned by the learned model.
    fixed = planner.fixed_inputs
    assert len(fixed) == 13 and fixed[3] and fixed[9] and not fixed[0] and not fixed[12]
    tol = planner.input_tolerance
    assert tol.shape == (13,) and np.all(tol[:12] == 1e-3) and tol[12] > 0
    info = json.loads(
        subprocess.run(
            [str(cli), "model", "info", str(model_path), "--json"],
            check=True,
            capture_output=True,
            text=True,
        ).stdout
    )
    assert [i["constant"] for i in info["inputs"]] == list(fixed)
    np.testing.assert_array_equal([i["min"] for i in info["inputs"]], planner.input_min)
    q_start, q_goal, payload = split(queries[0])
    noisy = q_start + np.array([5e-5, -5e-5, 5e-5, -5e-5, 5e-5, -5e-5])
    a = planner.plan(q_start, q_goal, payload=payload)
    b = planner.plan(noisy, q_goal, payload=payload)
    assert a.source == b.source == "learned"
    assert abs(b.duration - a.duration) / a.duration < 1e-3


def test_info_is_the_cli_model_info(planner, cli, model_path):
    info = planner.info
    assert len(info["joint_names"]) == planner.dof == 6
    assert info["robot_name"] == planner.robot_name
    assert info["scenario"] == planner.scenario
    assert info["training_queries"] == planner.training_queries
    inputs = info["inputs"]
    assert len(inputs) == 13
    assert [i["min"] for i in inputs] == planner.input_min.tolist()
    assert [i["max"] for i in inputs] == planner.input_max.tolist()
    assert [i["tolerance"] for i in inputs] == planner.input_tolerance.tolist()
    assert [i["constant"] for i in inputs] == planner.fixed_inputs
    assert all(("length_scale" in i) != i["constant"] for i in inputs)
    assert [i["name"] for i in inputs] == (
        [f"q_start[{j}]" for j in range(6)] + [f"q_goal[{j}]" for j in range(6)] + ["payload"]
    )
    assert tuple(info["payload_range"]) == planner.payload_range
    assert tuple(info["duration_range"]) == planner.duration_range
    assert info["dt"] == planner.dt
    assert info["dmp_basis"] == planner.dmp_settings["n_basis"]
    out = subprocess.run(
        [str(cli), "model", "info", str(model_path), "--json"],
        capture_output=True,
        text=True,
        check=True,
    )
    assert info == json.loads(out.stdout)
