#!/usr/bin/env python3
"""The shipped plans of a `tomp eval` run against the independent IPOPT transcription
(tools/ipopt_reference.py): duration sub-optimality of what the planner returned, on the first
COUNT test queries, in parallel, cached and resumable (run by hand; not part of the test suite).

  python3 -m venv /tmp/venv && /tmp/venv/bin/pip install casadi numpy
  /tmp/venv/bin/python tools/independent_reference.py URDF EVAL_JSON --count 100 [--intervals 96]
      [--jobs 2] [--cache runs/fixed/ipopt96.json[,other.json...]] [--reverse] [--com 0,0,0]
      [--into experiments/fixed.json]

EVAL_JSON is `tomp eval --json`'s output: its `queries` hold each test query's `x` (start, goal,
payload mass) and the shipped plan's `plan_duration`. The reference is solved at the nominal
limits (the shipped plans are held to them within the 5 % allowance) and must pass its own exact
1 kHz check; a reference that does not is reported and left out. With --into, the summary is
written as `independent_reference` into that JSON (the eval JSON itself by default).

--cache takes a comma-separated list: the first file is written, all are read, and before each
solve the others are re-read, so that two runs on two machines (or one forwards and one with
--reverse) share the work without solving a query twice.
"""
import json
import multiprocessing as mp
import os
import sys

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import ipopt_reference as ipr  # noqa: E402


def parse(argv):
    flags = {"--reverse": "--reverse" in argv}
    argv = [a for a in argv if a not in flags]
    opt = {"--count": "100", "--intervals": "96", "--jobs": "2", "--cache": None, "--com": "0,0,0", "--into": None, "--jerk": "5000"}
    pos = []
    i = 0
    while i < len(argv):
        if argv[i] in opt:
            opt[argv[i]] = argv[i + 1]
            i += 2
        else:
            pos.append(argv[i])
            i += 1
    if len(pos) != 2:
        sys.exit(__doc__)
    opt.update(flags)
    return pos[0], pos[1], opt


def job(args):
    urdf, q, n, jerk = args
    bodies = ipr.load(urdf)
    return ipr.solve(bodies, q["q_start"], q["q_goal"], q["payload_mass"], q["payload_com"], n, jerk, 1.2 * q["duration"])


def main():
    urdf, eval_path, opt = parse(sys.argv[1:])
    n, jerk, count = int(opt["--intervals"]), float(opt["--jerk"]), int(opt["--count"])
    com = [float(c) for c in opt["--com"].split(",")]
    ev = json.load(open(eval_path))
    queries = []
    for e in ev["queries"][:count]:
        x = e["x"]
        d = (len(x) - 1) // 2
        queries.append(dict(q_start=x[:d], q_goal=x[d : 2 * d], payload_mass=x[2 * d], payload_com=com, duration=e["plan_duration"], optimal=e["optimal_duration"], source=e.get("plan_source")))
    key = lambda q: json.dumps([q["q_start"], q["q_goal"], q["payload_mass"], q["payload_com"], n, jerk, ipr.WINDOW])
    caches = opt["--cache"].split(",") if opt["--cache"] else []
    mine = {}
    if caches and os.path.exists(caches[0]):
        mine = json.load(open(caches[0]))

    def others():
        seen = {}
        for c in caches[1:]:
            try:
                seen.update(json.load(open(c)))
            except (FileNotFoundError, json.JSONDecodeError):
                pass  # not written yet, or being replaced
        return seen

    todo = [q for q in queries if key(q) not in mine and key(q) not in others()]
    if opt["--reverse"]:
        todo.reverse()
    jobs = int(opt["--jobs"])
    print(f"{len(queries)} queries, {len(queries) - len(todo)} cached, {len(todo)} to solve with IPOPT (N = {n}) on {jobs} processes", flush=True)
    with mp.Pool(jobs) as pool:
        done = 0
        while todo:
            seen = others()
            batch = [q for q in todo[:jobs] if key(q) not in seen]
            todo = todo[jobs:]
            for q, r in zip(batch, pool.map(job, [(urdf, q, n, jerk) for q in batch])):
                done += 1
                mine[key(q)] = r
                if caches:
                    tmp = caches[0] + ".tmp"
                    json.dump(mine, open(tmp, "w"))
                    os.replace(tmp, caches[0])
                print(f"ipopt {done}: T_ref {r['T']:.5f} s, {r['cpu_s']:.1f} s CPU, peak {r['peak']:.5f}, {r['status']}", flush=True)
    cache = {**others(), **mine}
    ratios, tomp_ratios, cpu, failed = [], [], [], 0
    for q in queries:
        r = cache[key(q)]
        if not r["passed"]:
            failed += 1
            continue
        ratios.append(q["duration"] / r["T"])
        tomp_ratios.append(q["optimal"] / r["T"])
        cpu.append(r["cpu_s"])
    sub = 100.0 * (np.array(ratios) - 1.0)
    gt = 100.0 * (np.array(tomp_ratios) - 1.0)
    summary = {
        "queries": len(ratios),
        "intervals": n,
        "failed_references": failed,
        "subopt_pct": {"mean": float(sub.mean()), "max": float(sub.max()), "min": float(sub.min()), "within_1_pct": float(100.0 * np.mean(sub <= 1.0))},
        "ground_truth_subopt_pct": {"mean": float(gt.mean()), "max": float(gt.max()), "min": float(gt.min())},
        "ipopt_cpu_s": {"median": float(np.median(cpu)), "max": float(np.max(cpu))},
    }
    print(json.dumps(summary, indent=1))
    into = opt["--into"] or eval_path
    doc = json.load(open(into))
    doc["independent_reference"] = summary
    json.dump(doc, open(into, "w"), indent=1)
    print(f"wrote independent_reference into {into}")


if __name__ == "__main__":
    main()
