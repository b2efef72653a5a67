#!/usr/bin/env python3
"""The torque of shipped plans, recomputed by Pinocchio as a 1 kHz controller would run them.

For the test queries of a `tomp eval --json` run (their `x`: start as asked, goal, payload), the plan is
made again with the Python module (`tomp.Planner.load(MODEL)`, default settings: the shipped planner),
sampled at RATE Hz with the module's interpolation (`Trajectory.at_time`, quintic between the plan's
samples, as a controller interpolating them commands), and at every instant the joint torque is
recomputed with Pinocchio (PyPI `pin`): RNEA of the URDF chain with the payload as a body on the tip
frame and the rotor inertia of Drake's transmission tags (Pinocchio's armature), plus the URDF's
friction with the exact sign function, `damping * qd + friction * sign(qd)`. Nothing of tomp-dynamics
is used. Prints, and writes as JSON, each plan's peak |tau_j| / effort_j and how many exceed 1 + MARGIN.

    python3 -m venv /tmp/venv && /tmp/venv/bin/pip install pin numpy maturin
    /tmp/venv/bin/maturin build --release -m crates/python/Cargo.toml -i /tmp/venv/bin/python -o /tmp/wheels
    /tmp/venv/bin/pip install /tmp/wheels/tomp-*.whl
    /tmp/venv/bin/python tools/pinocchio_torque_check.py URDF MODEL EVAL_JSON [--count N] [--rate 1000]
        [--margin 0.05] [--com X,Y,Z] [--out check.json] [--tomp target/release/tomp]
"""
import argparse
import hashlib
import json
import os
import subprocess
import sys
import xml.etree.ElementTree as ET

import numpy as np
import pinocchio as pin
import tomp

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from pinocchio_reference import chain_xml, drake_armature  # noqa: E402


def friction_of(text, names):
    """(damping, friction) per joint name from the URDF's <dynamics> tags (0 where absent)."""
    damping, coulomb = {}, {}
    for j in ET.fromstring(text).iter("joint"):
        d = j.find("dynamics")
        if d is not None:
            damping[j.get("name")] = float(d.get("damping", 0.0))
            coulomb[j.get("name")] = float(d.get("friction", 0.0))
    return (np.array([damping.get(n, 0.0) for n in names]), np.array([coulomb.get(n, 0.0) for n in names]))


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("urdf", help="the URDF the model was trained for (checked against the model's SHA-256)")
    ap.add_argument("model")
    ap.add_argument("eval_json")
    ap.add_argument("--count", type=int, default=None)
    ap.add_argument("--rate", type=float, default=1000.0)
    ap.add_argument("--margin", type=float, default=0.05)
    ap.add_argument("--com", default="0,0,0", help="payload centre of mass in the tip frame (m)")
    ap.add_argument("--tip", default="tool0")
    ap.add_argument("--out", default=None)
    ap.add_argument("--tomp", default=os.environ.get("TOMP", "target/release/tomp"), help="the tomp CLI")
    a = ap.parse_args()

    planner = tomp.Planner.load(a.model)
    text = open(a.urdf).read()
    info = json.loads(subprocess.run([a.tomp, "model", "info", a.model, "--json"], check=True,
                                     capture_output=True, text=True).stdout)
    if hashlib.sha256(text.encode()).hexdigest() != info["urdf_sha256"]:
        sys.exit(f"{a.urdf} is not the URDF {a.model} was trained for")
    xml, _, path = chain_xml(text, a.tip)
    model = pin.buildModelFromXML(xml)
    for jname, value in drake_armature(text).items():
        if model.existJointName(jname):
            model.armature[model.joints[model.getJointId(jname)].idx_v] = value
    names = [model.names[i] for i in range(1, model.njoints)]
    if names != [j for j in path if j in names] or model.nv != planner.dof:
        sys.exit(f"chain mismatch: Pinocchio {names}, tomp {planner.dof} joints")
    damping, coulomb = friction_of(text, names)
    effort = np.array(model.effortLimit)
    fid = model.getFrameId(a.tip)
    com = np.array([float(v) for v in a.com.split(",")])
    queries = [q for q in json.load(open(a.eval_json))["queries"] if q.get("error") is None]
    if a.count:
        queries = queries[: a.count]
    d = planner.dof
    peaks, over, sources = [], 0, {}
    for i, q in enumerate(queries):
        x = np.array(q["x"], dtype=float)
        out = planner.plan(x[:d], x[d : 2 * d], payload=float(x[2 * d]))
        sources[out.source] = sources.get(out.source, 0) + 1
        pm = model.copy()
        frame = pm.frames[fid]
        pm.appendBodyToJoint(frame.parentJoint, pin.Inertia(float(x[2 * d]), com, np.zeros((3, 3))), frame.placement)
        pd = pm.createData()
        tr = out.trajectory
        T = float(tr.times[-1])
        ts = np.append(np.arange(0.0, T, 1.0 / a.rate), T)
        peak = 0.0
        for t in ts:
            qq, qd, qdd = tr.at_time(float(t))
            # Pinocchio's RNEA adds model.armature * qdd itself.
            tau = pin.rnea(pm, pd, qq, qd, qdd) + damping * qd + coulomb * np.sign(qd)
            peak = max(peak, float(np.max(np.abs(tau) / effort)))
        peaks.append(peak)
        over += peak > 1.0 + a.margin
        if (i + 1) % 100 == 0:
            print(f"{i + 1}/{len(queries)} checked, {over} over 1 + {a.margin}", flush=True)
    res = {"model": os.path.basename(a.model), "eval": os.path.basename(a.eval_json), "plans": len(peaks),
           "rate_hz": a.rate, "margin": a.margin, "over_margin": over, "sources": sources,
           "peak_utilization": {"max": max(peaks), "median": float(np.median(peaks)),
                                "p99": float(np.percentile(peaks, 99))},
           "pinocchio": pin.__version__}
    print(json.dumps(res, indent=2))
    if a.out:
        with open(a.out, "w") as f:
            json.dump(res, f, indent=2)
            f.write("\n")


if __name__ == "__main__":
    main()
