#!/usr/bin/env python3
"""Markdown tables of a `tomp eval` JSON (experiments/fixed.json, experiments/variable.json).

Usage: python3 tools/experiments_tables.py experiments/fixed.json
Only the standard library; numbers are printed as tomp wrote them (rounded for reading).
"""
import json
import statistics
import sys


def f(v, nd=2):
    return "n/a" if v is None else f"{v:.{nd}f}"


def main(path):
    e = json.load(open(path))
    print(f"### {e['scenario']}: {e['evaluated']} of {e['test_queries']} test queries solved by the optimal planner, "
          f"model trained at torque scale {e['model_torque_scale']}\n")
    print("| variant | time sub-opt ms mean (max) | sub-opt % mean (max) | torque violation % mean (max) | within 5 % | n |")
    print("| --- | --- | --- | --- | --- | --- |")
    for r in e["rows"]:
        print(f"| {r['variant']} | {f(r['time_subopt_ms']['mean'])} ({f(r['time_subopt_ms']['max'])}) | "
              f"{f(r['subopt_pct']['mean'])} ({f(r['subopt_pct']['max'])}) | "
              f"{f(r['torque_violation_pct']['mean'])} ({f(r['torque_violation_pct']['max'])}) | "
              f"{f(r['within_margin_pct'], 1)} % | {r['count']} |")
    lat, cpu = e["plan_latency_us"], e.get("plan_latency_cpu_us", {})
    print(f"\nPlan latency (shipped planner alone, one thread): median {f(lat['median'], 0)} us, p99 {f(lat['p99'], 0)} us wall; "
          f"thread CPU median {f(cpu.get('median'), 0)} us, p99 {f(cpu.get('p99'), 0)} us. "
          f"Optimal planner: median {f(e['optimal_solve_ms']['median'], 1)} ms, p99 {f(e['optimal_solve_ms']['p99'], 1)} ms (wall, 2 threads). "
          f"Refused: {e['refused']}.")
    q = e["queries"]
    sub = sorted((x["plan_duration"] - x["optimal_duration"]) / x["optimal_duration"] * 100
                 for x in q if x["plan_duration"] is not None)
    if sub:
        pct = lambda p: sub[min(len(sub) - 1, int(p * (len(sub) - 1) + 0.5))]
        print(f"Shipped-plan sub-optimality percentiles: median {pct(0.5):.2f} %, p90 {pct(0.9):.2f} %, p99 {pct(0.99):.2f} %.")
    ir = e.get("independent_reference")
    if ir:
        s, g = ir["subopt_pct"], ir["ground_truth_subopt_pct"]
        print(f"Against the independent IPOPT transcription ({ir['intervals']} intervals, first {ir['queries']} test queries, "
              f"{ir['failed_references']} failed references): shipped plans {s['mean']:.2f} % mean ({s['max']:.2f} % max, "
              f"{s['within_1_pct']:.0f} % within 1 %); the ground truth {g['mean']:.2f} % ({g['max']:.2f} % max).")
    r = e.get("ruckig")
    if r:
        t = r["tuning"]
        print(f"\nRuckig: acceleration limits {[round(a, 1) for a in r['accel_limits']]} rad/s^2 "
              f"(reference tau_max/M_jj at the stretched pose x {t['worst_case_scale']:.3f} from the worst case, "
              f"moved to x {t['scale']:.3f} for a mean violation of 5 %); T_ruckig / T_learned {r['mean_duration_ratio_to_learned']:.3f} "
              f"(scaled to the limit {f(r.get('mean_duration_ratio_to_learned_scaled'), 3)}), T_ruckig / T_optimal {r['mean_duration_ratio_to_optimal']:.3f}; "
              f"violation {f(r['torque_violation_pct']['mean'])} % mean ({f(r['torque_violation_pct']['max'])} % max), "
              f"{f(r['within_margin_pct'], 1)} % within 5 %; compute {f(r['compute_us']['median'], 1)} us median.")
        by = {}
        for x in q:
            by.setdefault(x["x"][-1], []).append(x)
        print("\n| payload (kg) | n | optimal T (s) median | Ruckig T | learned T | Ruckig violation % mean (max) | learned violation % mean (max) |")
        print("| --- | --- | --- | --- | --- | --- | --- |")
        for m in sorted(by):
            xs = by[m]
            med = lambda k: statistics.median(x[k] for x in xs if x[k] is not None)
            vio = lambda k: [max(0.0, (x[k] - 1) * 100) for x in xs if x[k] is not None]
            rv, lv = vio("ruckig_peak_utilization"), vio("plan_peak_utilization")
            print(f"| {m} | {len(xs)} | {med('optimal_duration'):.3f} | {med('ruckig_duration'):.3f} | {med('plan_duration'):.3f} | "
                  f"{statistics.mean(rv):.2f} ({max(rv):.2f}) | {statistics.mean(lv):.2f} ({max(lv):.2f}) |")
    w = e.get("warm_start")
    if w:
        print(f"\nWarm start ({w['queries']} queries, one thread, same loop): {f(w['warm_ms']['median'], 1)} ms median, "
              f"{f(w['warm_iterations']['mean'], 1)} SQP iterations mean, against cold {f(w['cold_ms']['median'], 1)} ms, "
              f"{f(w['cold_iterations']['mean'], 1)}; |T_warm - T_cold| / T_cold {f(w['duration_difference_pct']['mean'], 3)} % mean, "
              f"{f(w['duration_difference_pct']['max'], 3)} % max; {w['warm_failures']} warm failures.")
    o = e.get("outside")
    if o:
        print(f"\nOutside the boxes (both moved by {o['offset_m']} m, {len(o['queries'])} queries): {f(o['flagged_pct'], 1)} % flagged "
              f"(in the boxes: {f(o['in_box_flagged_pct'], 1)} %); novelty {f(o['novelty']['mean'])} mean ({f(o['novelty']['max'])} max) against "
              f"{f(o['in_box_novelty']['mean'])} ({f(o['in_box_novelty']['max'])}) in the boxes; returned plans {f(o['subopt_pct']['mean'], 1)} % "
              f"sub-optimal on average, the unflagged ones {f(o['unflagged_subopt_pct']['mean'], 1)} %.")
    a = e.get("active_learning")
    if a:
        print(f"\nActive learning ({a['criterion']}): MI {a['mi_samples_within_5pct']}, entropy {a['entropy_samples_within_5pct']}, "
              f"random {a.get('random_samples_within_5pct')} samples per box.\n")
        print("| method | s | n | shipped sub-opt % mean (max) | raw violation % mean (max) | refused |")
        print("| --- | --- | --- | --- | --- | --- |")
        for x in sorted(a["entries"], key=lambda x: (x["method"], x["samples"])):
            print(f"| {x['method']} | {x['samples']} | {x['n']} | {f(x['prolong']['subopt_pct']['mean'])} ({f(x['prolong']['subopt_pct']['max'])}) | "
                  f"{f(x['raw']['torque_violation_pct']['mean'])} ({f(x['raw']['torque_violation_pct']['max'])}) | {x['refused']} |")


if __name__ == "__main__":
    main(sys.argv[1])
