#!/usr/bin/env python3
"""Summary of experiments/run_measured_starts.sh: per cell folder, the three evaluations it wrote
(eval-noise1e-4.json, eval.json, eval-indep.json) reduced to the figures EXPERIMENTS.md quotes,
with the tomp version and commit and the machine, into one JSON.

    python3 tools/measured_starts_summary.py runs/fixed runs/ur5e --out experiments/measured_starts.json
"""
import argparse
import json
import os
import platform
import statistics
import subprocess


def git(*args):
    try:
        return subprocess.run(["git", *args], capture_output=True, text=True, check=True).stdout.strip()
    except (OSError, subprocess.CalledProcessError):
        return None


def cpu():
    try:
        out = subprocess.run(["lscpu"], capture_output=True, text=True, check=True).stdout
        for line in out.splitlines():
            if line.startswith("Model name:"):
                return line.split(":", 1)[1].strip()
    except (OSError, subprocess.CalledProcessError):
        pass
    return platform.processor()


def row(e, name):
    return next(r for r in e["rows"] if r["variant"] == name)


def subopt(e):
    """Mean and max sub-optimality (%) of the shipped plans, and their share within the margin."""
    r = row(e, "prolong")
    return {"mean": r["subopt_pct"]["mean"], "max": r["subopt_pct"]["max"],
            "within_torque_margin_pct": r["within_margin_pct"], "count": r["count"]}


def sources(e):
    s = [q.get("plan_source") for q in e["queries"] if q.get("error") is None]
    return {k: s.count(k) for k in sorted(set(s))}


def cell(folder):
    noise = json.load(open(os.path.join(folder, "eval-noise1e-4.json")))
    base = json.load(open(os.path.join(folder, "eval.json")))
    indep = json.load(open(os.path.join(folder, "eval-indep.json")))
    n = noise["start_noise"]
    def optional(name):
        path = os.path.join(folder, name)
        return json.load(open(path)) if os.path.exists(path) else None

    torque = optional("torque-noise1e-4.json")
    nov = lambda e: statistics.mean(q["novelty"] for q in e["queries"] if q["novelty"] == q["novelty"])
    return {
        "scenario": base["scenario"],
        "noise_1e-4": {
            "queries": n["queries"],
            "learned": n["learned"],
            "learned_pct": 100.0 * n["learned"] / n["queries"],
            "learned_unperturbed": n["learned_unperturbed"],
            "duration_change_pct": n["duration_change_pct"],
            "within_0_1_pct": n["within_0_1_pct"],
            "compared": n["compared"],
            "refused": noise["refused"],
            "sources": sources(noise),
            "shipped": subopt(noise),
            "pinocchio_1khz": torque,
        },
        "generator_queries": {
            "queries": base["evaluated"],
            "start_noise_rad": base["start_noise"]["amplitude_rad"],
            "shipped": subopt(base),
            "novelty_mean": nov(base),
            "fallback": base["fallback"],
            "plan_latency_cpu_us": base["plan_latency_cpu_us"],
        },
        "independent_ik_queries": {
            "queries": indep["evaluated"],
            "start_noise_rad": indep["start_noise"]["amplitude_rad"],
            "shipped": subopt(indep),
            "novelty_mean": nov(indep),
            "fallback": indep["fallback"],
            "pinocchio_1khz": optional("torque-indep.json"),
        },
        "subopt_gap_pct_points": subopt(indep)["mean"] - subopt(base)["mean"],
    }


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("cells", nargs="+")
    ap.add_argument("--out", required=True)
    a = ap.parse_args()
    version = None
    try:
        for line in open("Cargo.toml"):
            if line.startswith("version"):
                version = line.split("=")[1].strip().strip('"')
                break
    except OSError:
        pass
    out = {"version": version, "commit": git("rev-parse", "HEAD"), "machine": cpu(),
           "reference": "tomp optimal planner, the scenario's fine transcription, nominal limits",
           "cells": {os.path.basename(os.path.normpath(c)): cell(c) for c in a.cells}}
    with open(a.out, "w") as f:
        json.dump(out, f, indent=2)
        f.write("\n")
    for name, c in out["cells"].items():
        n, g, i = c["noise_1e-4"], c["generator_queries"], c["independent_ik_queries"]
        print(f"{name}: +-1e-4 rad: {n['learned_pct']:.1f} % learned, duration change max "
              f"{n['duration_change_pct']['max']:.4f} %, {n['within_0_1_pct']} of {n['compared']} within 0.1 %, "
              f"{n['shipped']['within_torque_margin_pct']:.1f} % within the torque margin; sub-optimality "
              f"{g['shipped']['mean']:.3f} % (generator) vs {i['shipped']['mean']:.3f} % (independent IK)")


if __name__ == "__main__":
    main()
