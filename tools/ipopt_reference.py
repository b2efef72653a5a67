#!/usr/bin/env python3
"""IPOPT reference for tomp-optimal: the same time-optimal problem on a fine transcription, under
the same exact-physics rule, independently written (run by hand; not part of the test suite).

Problem: from a start state (q_start, qd_start, qdd_start; default at rest) to rest at q_goal,
piecewise-constant jerk on N uniform intervals of normalised time (default
N = 96), one global duration T, |tau| <= s tau_max, velocity and jerk limits, no regulariser (the
true optimum of the transcription). Dynamics: an independent RNEA written here from the URDF
(link-frame Newton-Euler), the armature (drake:rotor_inertia * drake:gear_ratio^2), viscous
(damping) and Coulomb (friction) friction, and a point payload at payload_com in the tip frame.

Exact-physics rule (as tomp-optimal): the knot torque rows bound the exact Coulomb term
c sign(qd) (sign(0) = 0) by C1 smoothsteps U(qd) >= sign(qd) >= L(qd) that differ from it only
for |qd| < 0.2 rad/s; the result is then re-checked at 1 kHz (plus every velocity reversal's
one-sided limits) with exact friction, and the knots next to an interval over
check_tolerance = 1.001 are tightened below what they carry and the problem re-solved (at most
6 times, warm-started). A reference
that never passes its own check is reported as such and left out of the ratios.

  python3 -m venv /tmp/venv && /tmp/venv/bin/pip install casadi numpy
  OUT_JSON=/tmp/tomp_32.json cargo run --release -p tomp-optimal --example robustness -- 12 mixed 32 7
  /tmp/venv/bin/python tools/ipopt_reference.py fixtures/robots/irb1100_4_058.urdf /tmp/tomp_32.json \
      [more tomp JSONs of the same queries] [--intervals 96] [--cache ref.json] [--jerk 5000] [--cached-only]

or everything at once: tools/compare_optimal.sh. Each JSON is the robustness example's OUT_JSON
(queries with tomp's duration); the references are solved once per query (cached in --cache) and
every JSON is compared with them: T / T_ref per query, mean and max.

Moving starts: a query's optional "qd_start" and "qdd_start" (the moving_start example's OUT_JSON
has them), or --qd-start and --qdd-start (comma-separated, one value per joint) for every query
that has none; the start rows are V[:, 0] = T qd_start and A[:, 0] = T^2 qdd_start.

  OUT_JSON=/tmp/moving_ur5e.json cargo run --release -p tomp-optimal --example moving_start -- ur5e 4
  /work/venv/bin/python tools/ipopt_reference.py fixtures/robots/ur5e.urdf /tmp/moving_ur5e.json
"""
import json
import sys
import time
import xml.etree.ElementTree as ET

import casadi as ca
import numpy as np

DRAKE = "{http://drake.mit.edu}"


def rpy_matrix(r, p, y):
    cr, sr, cp, sp, cy, sy = np.cos(r), np.sin(r), np.cos(p), np.sin(p), np.cos(y), np.sin(y)
    rx = np.array([[1, 0, 0], [0, cr, -sr], [0, sr, cr]])
    ry = np.array([[cp, 0, sp], [0, 1, 0], [-sp, 0, cp]])
    rz = np.array([[cy, -sy, 0], [sy, cy, 0], [0, 0, 1]])
    return rz @ ry @ rx


def vec(s, default="0 0 0"):
    return np.array([float(x) for x in (s if s is not None else default).split()])


def load(path):
    root = ET.parse(path).getroot()
    links = {l.get("name"): l for l in root.findall("link")}
    joints = root.findall("joint")
    by_parent = {}
    for j in joints:
        by_parent.setdefault(j.find("parent").get("link"), []).append(j)
    arm = {}
    for t in root.findall("transmission"):
        jn = t.find("joint").get("name")
        act = t.find("actuator")
        g = act.find(DRAKE + "gear_ratio") if act is not None else None
        r = act.find(DRAKE + "rotor_inertia") if act is not None else None
        if g is not None and r is not None:
            arm[jn] = float(r.get("value")) * float(g.get("value")) ** 2
    # Walk the chain from base_link down the unique actuated path.
    chain = []  # (joint element, child link)
    cur = "base_link"
    while cur in by_parent:
        j = by_parent[cur][0]
        chain.append(j)
        cur = j.find("child").get("link")
    bodies = []
    for j in chain:
        o = j.find("origin")
        xyz = vec(o.get("xyz") if o is not None else None)
        rpy = vec(o.get("rpy") if o is not None else None)
        child = links[j.find("child").get("link")]
        inert = child.find("inertial")
        if inert is not None:
            io = inert.find("origin")
            c = vec(io.get("xyz") if io is not None else None)
            rc = rpy_matrix(*vec(io.get("rpy") if io is not None else None))
            m = float(inert.find("mass").get("value"))
            e = inert.find("inertia")
            g = {k: float(e.get(k)) for k in ["ixx", "ixy", "ixz", "iyy", "iyz", "izz"]}
            ic = np.array([[g["ixx"], g["ixy"], g["ixz"]], [g["ixy"], g["iyy"], g["iyz"]], [g["ixz"], g["iyz"], g["izz"]]])
            ic = rc @ ic @ rc.T
        else:
            c, m, ic = np.zeros(3), 0.0, np.zeros((3, 3))
        b = dict(name=j.get("name"), type=j.get("type"), xyz=xyz, R=rpy_matrix(*rpy), m=m, c=c, I=ic)
        if b["type"] != "fixed":
            b["axis"] = vec(j.find("axis").get("xyz"))
            lim = j.find("limit")
            b["lower"], b["upper"] = float(lim.get("lower")), float(lim.get("upper"))
            b["effort"], b["velocity"] = float(lim.get("effort")), float(lim.get("velocity"))
            d = j.find("dynamics")
            b["damping"] = float(d.get("damping", 0)) if d is not None else 0.0
            b["friction"] = float(d.get("friction", 0)) if d is not None else 0.0
            b["armature"] = arm.get(b["name"], 0.0)
        bodies.append(b)
    return bodies


def axis_rot(axis, q):
    # Rodrigues, symbolic angle.
    k = ca.DM(axis)
    kx = ca.vertcat(ca.horzcat(0, -axis[2], axis[1]), ca.horzcat(axis[2], 0, -axis[0]), ca.horzcat(-axis[1], axis[0], 0))
    return ca.DM.eye(3) + ca.sin(q) * kx + (1 - ca.cos(q)) * (kx @ kx) + 0 * k[0]


def rnea(bodies, q, qd, qdd, payload_mass, payload_com, coulomb="exact"):
    """tau for the actuated joints (link-frame Newton-Euler; fixed joints merged as rigid links).

    coulomb: "exact" (c sign(qd), sign(0) = 0), "none" (left out: the rows add their bounds),
    or a float v_s for c tanh(qd / v_s)."""
    n = len(bodies)
    w = ca.DM.zeros(3)
    wd = ca.DM.zeros(3)
    a = ca.DM([0, 0, 9.81])  # base acceleration = -gravity
    Rs, ws, wds, accs = [], [], [], []
    qi = 0
    for b in bodies:
        R = ca.DM(b["R"])
        if b["type"] != "fixed":
            R = R @ axis_rot(b["axis"], q[qi])
        Rt = R.T
        p = ca.DM(b["xyz"])
        a_new = Rt @ (a + ca.cross(wd, p) + ca.cross(w, ca.cross(w, p)))
        w_new = Rt @ w
        wd_new = Rt @ wd
        if b["type"] != "fixed":
            ax = ca.DM(b["axis"])
            wd_new = wd_new + ax * qdd[qi] + ca.cross(w_new, ax * qd[qi])
            w_new = w_new + ax * qd[qi]
            qi += 1
        w, wd, a = w_new, wd_new, a_new
        Rs.append(R)
        ws.append(w)
        wds.append(wd)
        accs.append(a)
    # Payload: point mass at the last frame's origin + com (com given in that frame).
    f = ca.DM.zeros(3)
    nn = ca.DM.zeros(3)
    taus = [None] * n
    for i in reversed(range(n)):
        b = bodies[i]
        c = ca.DM(b["c"])
        I = ca.DM(b["I"])
        ac = accs[i] + ca.cross(wds[i], c) + ca.cross(ws[i], ca.cross(ws[i], c))
        F = b["m"] * ac
        N = I @ wds[i] + ca.cross(ws[i], I @ ws[i])
        if i + 1 < n:
            R1 = Rs[i + 1]
            p1 = ca.DM(bodies[i + 1]["xyz"])
            f_child = R1 @ f
            n_child = R1 @ nn + ca.cross(p1, f_child)
        else:
            f_child = ca.DM.zeros(3)
            n_child = ca.DM.zeros(3)
            if payload_mass > 0:
                r = ca.DM(payload_com)
                ap = accs[i] + ca.cross(wds[i], r) + ca.cross(ws[i], ca.cross(ws[i], r))
                f_child = payload_mass * ap
                n_child = ca.cross(r, f_child)
        f = F + f_child
        nn = N + ca.cross(c, F) + n_child
        taus[i] = nn
    out = []
    qi = 0
    for i, b in enumerate(bodies):
        if b["type"] == "fixed":
            continue
        t = ca.dot(taus[i], ca.DM(b["axis"]))
        t = t + b["armature"] * qdd[qi] + b["damping"] * qd[qi]
        if coulomb == "exact":
            t = t + b["friction"] * ca.sign(qd[qi])
        elif coulomb != "none":
            t = t + b["friction"] * ca.tanh(qd[qi] / coulomb)
        out.append(t)
        qi += 1
    return ca.vertcat(*out)


WINDOW = 0.2  # rad/s, tomp-optimal's default friction_window
TOL = 1.001  # tomp-optimal's default check_tolerance


def smoothstep(x):
    x = ca.fmin(ca.fmax(x, 0), 1)
    return x * x * (3 - 2 * x)


def sign_bounds(v):
    """(U, L) with U(v) >= sign(v) >= L(v), equal to sign(v) for |v| >= WINDOW (C1)."""
    u = ca.if_else(v >= 0, 1.0, 2 * smoothstep(1 + v / WINDOW) - 1)
    l = ca.if_else(v <= 0, -1.0, 2 * smoothstep(v / WINDOW) - 1)
    return u, l


def cubic_state(Q, V, A, T, big_n, k, tau):
    """State at time tau (s) into interval k of the numeric solution (constant jerk)."""
    h = T / big_n
    q, qd, qdd = Q[:, k], V[:, k] / T, A[:, k] / T**2
    jerk = (A[:, k + 1] - A[:, k]) / T**2 / h
    return (q + tau * (qd + tau * (qdd / 2 + tau * jerk / 6)), qd + tau * (qdd + tau * jerk / 2), qdd + tau * jerk)


def exact_check(tau_exact, Q, V, A, T, big_n, tmax):
    """Peak exact-friction utilisation per interval and joint at 1 kHz, the knots, the midpoints and
    both sides of every velocity reversal; returns it as an (N, n) array, and the utilisation at
    each knot, (N + 1, n)."""
    n = Q.shape[0]
    h = T / big_n
    per = np.zeros((big_n, n))
    knot = np.zeros((big_n + 1, n))
    for k in range(big_n):
        ta = k * h
        taus = [0.0, h / 2, h] + [i * 1e-3 - ta for i in range(int(np.ceil(ta / 1e-3)), int(np.floor((ta + h) / 1e-3)) + 1) if 0 < i * 1e-3 - ta < h]
        sides = [(t, None, 0.0) for t in taus]
        qd0, a0 = V[:, k] / T, A[:, k] / T**2
        jk = (A[:, k + 1] - A[:, k]) / T**2 / h
        for j in range(n):
            roots = np.roots([jk[j] / 2, a0[j], qd0[j]]) if abs(jk[j]) > 0 else ([-qd0[j] / a0[j]] if a0[j] != 0 else [])
            for r in roots:
                if np.isreal(r) and 0 < np.real(r) < h:
                    r = float(np.real(r))
                    sides += [(r, j, 1.0), (r, j, -1.0)]
        for t, j, sgn in sides:
            q, qd, qdd = cubic_state(Q, V, A, T, big_n, k, t)
            if j is not None:
                qd = qd.copy()
                qd[j] = sgn * 1e-12
            tau = np.array(tau_exact(q, qd, qdd)).ravel()
            per[k] = np.maximum(per[k], np.abs(tau) / tmax)
            if j is None and t == 0.0:
                knot[k] = np.abs(tau) / tmax
            if j is None and t == h and k + 1 == big_n:
                knot[k + 1] = np.abs(tau) / tmax
    return per, knot


def initial_shape(qs, qd0, qdd0, qg, t, big_n):
    """The quintic in normalised time from (qs, T qd0, T^2 qdd0) to rest at qg: (Q, V, A) knots."""
    s = np.linspace(0, 1, big_n + 1)
    v0, a0 = t * np.asarray(qd0), t * t * np.asarray(qdd0)
    # p(s) = c0 + c1 s + c2 s^2 + c3 s^3 + c4 s^4 + c5 s^5 with the end conditions at s = 1.
    m = np.array([[1, 1, 1], [3, 4, 5], [6, 12, 20]], dtype=float)
    rhs = np.stack([qg - qs - v0 - a0 / 2, -v0 - a0, -a0])
    c3, c4, c5 = np.linalg.solve(m, rhs)
    c = [qs, v0, a0 / 2, c3, c4, c5]
    p = sum(ci[:, None] * s**i for i, ci in enumerate(c))
    pv = sum(i * ci[:, None] * s ** (i - 1) for i, ci in enumerate(c) if i > 0)
    pa = sum(i * (i - 1) * ci[:, None] * s ** (i - 2) for i, ci in enumerate(c) if i > 1)
    return p, pv, pa


def solve(bodies, q_start, q_goal, mass, com, big_n, jerk, t_guess, scale=1.0, qd_start=None, qdd_start=None):
    """IPOPT on the fine transcription with the exact-physics rule, from the start state
    (q_start, qd_start, qdd_start; velocity and acceleration default to rest) to rest at q_goal;
    returns a dict."""
    act = [b for b in bodies if b["type"] != "fixed"]
    n = len(act)
    qsym, vsym, asym = ca.SX.sym("q", n), ca.SX.sym("v", n), ca.SX.sym("a", n)
    tau_rows = ca.Function("tau", [qsym, vsym, asym], [rnea(bodies, qsym, vsym, asym, mass, com, "none")])
    tau_exact = ca.Function("tau_exact", [qsym, vsym, asym], [rnea(bodies, qsym, vsym, asym, mass, com, "exact")])
    coul = np.array([b["friction"] for b in act])
    sigma = 1.0 / big_n
    vmax = np.array([b["velocity"] for b in act])
    tmax = scale * np.array([b["effort"] for b in act])
    lo = np.array([b["lower"] for b in act])
    up = np.array([b["upper"] for b in act])
    qs, qg = np.array(q_start), np.array(q_goal)
    qd0 = np.zeros(n) if qd_start is None else np.array(qd_start, dtype=float)
    qdd0 = np.zeros(n) if qdd_start is None else np.array(qdd_start, dtype=float)
    fac = np.ones((big_n + 1, n))
    init = None
    t_total = 0.0
    for refinement in range(7):
        opti = ca.Opti()
        T = opti.variable()
        Q = opti.variable(n, big_n + 1)
        V = opti.variable(n, big_n + 1)  # v' = T qd
        A = opti.variable(n, big_n + 1)  # a' = T^2 qdd
        opti.minimize(T)
        opti.subject_to(Q[:, 0] == qs)
        opti.subject_to(Q[:, big_n] == qg)
        opti.subject_to(V[:, 0] == T * qd0)
        opti.subject_to(A[:, 0] == T**2 * qdd0)
        for X in (V, A):
            opti.subject_to(X[:, big_n] == 0)
        opti.subject_to(V[:, 1:] == V[:, :-1] + sigma / 2 * (A[:, :-1] + A[:, 1:]))
        opti.subject_to(Q[:, 1:] == Q[:, :-1] + sigma * V[:, :-1] + sigma**2 * (A[:, :-1] / 3 + A[:, 1:] / 6))
        opti.subject_to(opti.bounded(0.01, T, 10.0))
        for k in range(1, big_n):
            opti.subject_to(opti.bounded(lo, Q[:, k], up))
            opti.subject_to(opti.bounded(-vmax * T, V[:, k], vmax * T))
            qd = V[:, k] / T
            base = tau_rows(Q[:, k], qd, A[:, k] / T**2)
            for j in range(n):
                u, l = sign_bounds(qd[j])
                lim = tmax[j] * fac[k, j]
                opti.subject_to(base[j] + coul[j] * u <= lim)
                opti.subject_to(base[j] + coul[j] * l >= -lim)
        for k in range(big_n):
            opti.subject_to(opti.bounded(-sigma * jerk * T**3, A[:, k + 1] - A[:, k], sigma * jerk * T**3))
        if init is None and not (qd0.any() or qdd0.any()):
            # Minimum-jerk straight line (quintic) at t_guess.
            s = np.linspace(0, 1, big_n + 1)
            p = 10 * s**3 - 15 * s**4 + 6 * s**5
            pv = 30 * s**2 - 60 * s**3 + 30 * s**4
            pa = 60 * s - 180 * s**2 + 120 * s**3
            d = (qg - qs)[:, None]
            init = (t_guess, qs[:, None] + d * p, d * pv, d * pa)
        elif init is None:
            # The quintic from the start state to rest at the goal, at t_guess.
            init = (t_guess, *initial_shape(qs, qd0, qdd0, qg, t_guess, big_n))
        opti.set_initial(T, init[0])
        opti.set_initial(Q, init[1])
        opti.set_initial(V, init[2])
        opti.set_initial(A, init[3])
        opti.solver("ipopt", {"print_time": False}, {"print_level": 0, "tol": 1e-9, "max_iter": 3000, "mu_strategy": "adaptive"})
        t0 = time.process_time()
        try:
            sol = opti.solve()
            status = "Solve_Succeeded"
            val = sol.value
        except RuntimeError as e:
            status = str(e).splitlines()[-1][:60]
            val = opti.debug.value
        t_total += time.process_time() - t0
        Tv, Qv, Vv, Av = float(val(T)), np.array(val(Q)), np.array(val(V)), np.array(val(A))
        init = (Tv, Qv, Vv, Av)
        per, knot = exact_check(tau_exact, Qv, Vv, Av, Tv, big_n, tmax)
        peak = float(per.max())
        if status != "Solve_Succeeded":
            break
        if peak <= TOL:
            break
        # As tomp-optimal: tighten both knots of a failing interval below what they carry now.
        for k, j in zip(*np.nonzero(per > TOL)):
            for kk in (k, k + 1):
                fac[kk, j] = min(fac[kk, j], max(knot[kk, j], 0.5)) / (per[k, j] * (1 + 2e-4))
    return dict(T=Tv, cpu_s=t_total, status=status, peak=peak, refinements=refinement, passed=status == "Solve_Succeeded" and peak <= TOL)


def tomp_peak(bodies, q, scale=1.0):
    """The exact-friction 1 kHz torque peak of tomp's own trajectory (a query's "knots", as the
    moving_start example writes them) under this file's dynamics: an independent check."""
    act = [b for b in bodies if b["type"] != "fixed"]
    n = len(act)
    qsym, vsym, asym = ca.SX.sym("q", n), ca.SX.sym("v", n), ca.SX.sym("a", n)
    com = q.get("payload_com", [0, 0, 0])
    tau_exact = ca.Function("tau_exact", [qsym, vsym, asym], [rnea(bodies, qsym, vsym, asym, q["payload_mass"], com, "exact")])
    k = q["knots"]
    t = q["duration"]
    Q = np.array(k["q"]).reshape(-1, n).T
    big_n = Q.shape[1] - 1
    V = np.array(k["qd"]).reshape(-1, n).T * t
    A = np.array(k["qdd"]).reshape(-1, n).T * t * t
    tmax = scale * np.array([b["effort"] for b in act])
    per, _ = exact_check(tau_exact, Q, V, A, t, big_n, tmax)
    return float(per.max())


def main():
    args = sys.argv[1:]
    opt = {"--intervals": "96", "--jerk": "5000", "--cache": None, "--qd-start": None, "--qdd-start": None}
    cached_only = "--cached-only" in args
    args = [a for a in args if a != "--cached-only"]
    files = []
    i = 1
    urdf = args[0]
    while i < len(args):
        if args[i] in opt:
            opt[args[i]] = args[i + 1]
            i += 2
        else:
            files.append(args[i])
            i += 1
    big_n, jerk = int(opt["--intervals"]), float(opt["--jerk"])
    parse = lambda v: None if v is None else [float(x) for x in v.split(",")]
    qd_all, qdd_all = parse(opt["--qd-start"]), parse(opt["--qdd-start"])
    bodies = load(urdf)
    runs = [json.load(open(f)) for f in files]
    queries = runs[0]
    cache = {}
    if opt["--cache"]:
        try:
            cache = json.load(open(opt["--cache"]))
        except FileNotFoundError:
            pass
    refs = []
    print(f"# IPOPT reference, N = {big_n}, jerk {jerk}, exact friction checked at 1 kHz (tolerance {TOL})")
    print("| query | payload (kg) | T_ref (s) | IPOPT CPU (s) | refinements | exact 1 kHz peak | status |")
    print("| --- | --- | --- | --- | --- | --- | --- |")
    for qi, q in enumerate(queries):
        qd0, qdd0 = q.get("qd_start", qd_all), q.get("qdd_start", qdd_all)
        moving = any(v != 0 for v in (qd0 or []) + (qdd0 or []))
        key_items = [q["q_start"], q["q_goal"], q["payload_mass"], q.get("payload_com", [0, 0, 0]), big_n, jerk, WINDOW]
        if moving:
            key_items += [qd0, qdd0]
        key = json.dumps(key_items)
        if key not in cache and cached_only:
            refs.append(None)
            continue
        if key not in cache:
            cache[key] = solve(bodies, q["q_start"], q["q_goal"], q["payload_mass"], q.get("payload_com", [0, 0, 0]), big_n, jerk, 1.2 * q["duration"], qd_start=qd0, qdd_start=qdd0)
            if opt["--cache"]:
                json.dump(cache, open(opt["--cache"], "w"))
        r = cache[key]
        refs.append(r)
        print(f"| {qi} | {q['payload_mass']:.2f} | {r['T']:.5f} | {r['cpu_s']:.1f} | {r['refinements']} | {r['peak']:.5f} | {r['status']}{'' if r['passed'] else ' (check failed)'} |", flush=True)
        if "knots" in q:
            print(f"|   tomp {q['duration']:.5f} s: its exact 1 kHz peak under these dynamics {tomp_peak(bodies, q):.5f} |", flush=True)
    print()
    print("| tomp run | queries | T / T_ref mean | max | min | tomp CPU median (ms) | IPOPT CPU median (s) |")
    print("| --- | --- | --- | --- | --- | --- | --- |")
    for f, run in zip(files, runs):
        ratios = [r0["duration"] / ref["T"] for r0, ref in zip(run, refs) if ref and ref["passed"] and r0["status"] == "Solved"]
        cpu = np.median([r0["cpu_ms"] for r0 in run])
        ipc = np.median([ref["cpu_s"] for ref in refs if ref])
        print(f"| {f} | {len(ratios)} | {np.mean(ratios):.5f} | {np.max(ratios):.5f} | {np.min(ratios):.5f} | {cpu:.1f} | {ipc:.1f} |")


def tau_check(urdf):
    """Prints tau at the reference state of `TAU_CHECK=1 cargo run --example sweep` (2 kg payload)."""
    bodies = load(urdf)
    q = ca.DM([0.3, -0.4, 0.5, -0.6, 0.7, -0.8])
    qd = ca.DM([1.0, -0.5, 0.8, 2.0, -1.5, 3.0])
    qdd = ca.DM([5.0, -4.0, 3.0, -20.0, 15.0, -30.0])
    for com in ([0, 0, 0], [0, 0, 0.03]):
        print(f"tau (exact friction, 2 kg at {com})", np.array(rnea(bodies, q, qd, qdd, 2.0, com, "exact")).ravel().tolist())


if __name__ == "__main__":
    if len(sys.argv) > 2 and sys.argv[2] == "--tau-check":
        tau_check(sys.argv[1])
    else:
        main()
