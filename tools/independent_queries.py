#!/usr/bin/env python3
"""Test queries for `tomp eval --queries` from an inverse kinematics tomp does not use.

Random tool poses uniform in each box of a scenario (one of the region's orientations at random), each
solved by damped least squares on Pinocchio's kinematics of the scenario's URDF (PyPI package `pin`),
started from the nearest pool point of that box (`tomp sample` output; the seed only picks the arm's
configuration branch), plus a random payload from the scenario's set. The joints come out as a numerical
IK leaves them: a joint the cell holds at 0 reads 1e-13 rather than the closed form's exact value, as a
controller's own IK or an encoder would give it.

    python3 -m venv /tmp/venv && /tmp/venv/bin/pip install pin numpy
    target/release/tomp sample --scenario fixtures/scenarios/fixed.toml --out /tmp/pools.json
    /tmp/venv/bin/python tools/independent_queries.py fixtures/scenarios/fixed.toml /tmp/pools.json \
        --count 1000 --seed 4242 --out /tmp/queries.csv
    target/release/tomp eval --scenario fixtures/scenarios/fixed.toml --model MODEL --queries /tmp/queries.csv ...

Writes one query a line, x = (q_start, q_goal, payload) as `tomp eval --queries` reads them. Every
pose is checked after the solve (position error < 1e-9 m, orientation < 1e-9 rad, within the joint
limits); a pose the solver does not reach so is drawn again, and the count of those is printed.
"""
import argparse
import json
import math
import os
import sys
import tomllib

import numpy as np
import pinocchio as pin


def rotations(orientation):
    """The region's tool orientations: rpy (Rz Ry Rx, degrees) and separate X / Y tilts of the base frame."""
    d = math.pi / 180.0
    r, p, y = (v * d for v in orientation.get("rpy_deg", [0.0, 0.0, 0.0]))
    r0 = pin.rpy.rpyToMatrix(r, p, y)
    out = [r0]
    if orientation.get("combine", "separate") != "separate":
        sys.exit("only the `separate` tilt combination is supported")
    for a in orientation.get("tilt_x_deg", []):
        out.append(pin.AngleAxis(a * d, np.array([1.0, 0.0, 0.0])).matrix() @ r0)
    for b in orientation.get("tilt_y_deg", []):
        out.append(pin.AngleAxis(b * d, np.array([0.0, 1.0, 0.0])).matrix() @ r0)
    return out


def dls(model, data, frame, target, q0, lower, upper, iters=200, damping=1e-6):
    """Damped least squares on the 6-D pose error in the tool frame, clamped to the joint limits."""
    q = q0.copy()
    for _ in range(iters):
        pin.forwardKinematics(model, data, q)
        pin.updateFramePlacement(model, data, frame)
        err = pin.log6(data.oMf[frame].actInv(target)).vector
        if np.linalg.norm(err) < 1e-12:
            break
        J = pin.computeFrameJacobian(model, data, q, frame, pin.LOCAL)
        dq = J.T @ np.linalg.solve(J @ J.T + damping * np.eye(6), err)
        q = np.clip(q + dq, lower, upper)
    pin.forwardKinematics(model, data, q)
    pin.updateFramePlacement(model, data, frame)
    m = data.oMf[frame]
    pos = np.linalg.norm(m.translation - target.translation)
    rot = np.linalg.norm(pin.log3(m.rotation.T @ target.rotation))
    return q, pos, rot


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("scenario", help="scenario TOML (its [robot] urdf and tip, [[regions]], [payloads])")
    ap.add_argument("pools", help="pools JSON written by `tomp sample` for the same scenario (IK seeds)")
    ap.add_argument("--count", type=int, default=1000)
    ap.add_argument("--seed", type=int, default=4242)
    ap.add_argument("--out", required=True)
    a = ap.parse_args()

    with open(a.scenario, "rb") as f:
        sc = tomllib.load(f)
    urdf = os.path.join(os.path.dirname(os.path.abspath(a.scenario)), sc["robot"]["urdf"])
    model = pin.buildModelFromUrdf(urdf)
    data = model.createData()
    tip = sc["robot"].get("tip", "tool0")
    if not model.existFrame(tip):
        sys.exit(f"{urdf}: no frame {tip!r}; name the tip in the scenario's [robot] tip")
    frame = model.getFrameId(tip)
    lower, upper = model.lowerPositionLimit.copy(), model.upperPositionLimit.copy()
    with open(a.pools) as f:
        pools = json.load(f)
    regions = sc["regions"]
    if len(pools["regions"]) != len(regions):
        sys.exit(f"{a.pools}: {len(pools['regions'])} regions, the scenario has {len(regions)}")
    seeds = []
    for pr in pools["regions"]:
        qs = np.array(pr["q"], dtype=float)
        pos = []
        for q in qs:
            pin.forwardKinematics(model, data, q)
            pin.updateFramePlacement(model, data, frame)
            pos.append(data.oMf[frame].translation.copy())
        seeds.append((qs, np.array(pos)))
    rots = [rotations(r.get("orientation", {})) for r in regions]
    masses = sc["payloads"]["masses_kg"]
    rng = np.random.default_rng(a.seed)
    rows, redrawn = [], 0
    while len(rows) < a.count:
        x = []
        for r, region in enumerate(regions):
            c, s = np.array(region["centre"]), np.array(region["size"])
            while True:
                p = c - 0.5 * s + s * rng.random(3)
                rot = rots[r][rng.integers(len(rots[r]))]
                target = pin.SE3(rot, p)
                qs, pos = seeds[r]
                q0 = qs[np.argmin(np.linalg.norm(pos - p, axis=1))]
                q, ep, er = dls(model, data, frame, target, q0, lower, upper)
                if ep < 1e-9 and er < 1e-9 and np.all(q >= lower) and np.all(q <= upper):
                    break
                redrawn += 1
            x.extend(q.tolist())
        x.append(float(masses[rng.integers(len(masses))]))
        rows.append(x)
    with open(a.out, "w") as f:
        f.write("# q_start, q_goal, payload: random poses in the boxes of %s, damped least squares on Pinocchio %s\n"
                % (os.path.basename(a.scenario), pin.__version__))
        for x in rows:
            f.write(",".join(repr(v) for v in x) + "\n")
    print(f"wrote {len(rows)} queries to {a.out} ({redrawn} poses redrawn)")


if __name__ == "__main__":
    main()
