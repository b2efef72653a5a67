#!/usr/bin/env python3
"""Assemble an experiment JSON (experiments/fixed.json, variable.json) from `tomp eval` outputs.

  python3 tools/merge_eval.py EVAL_JSON --out OUT [--topp TOPP_EVAL_JSON] [--sweep SWEEP_JSON]
      [--carry OLD_JSON:key[,key...]] [--attach key=JSON_FILE ...] [--set key=JSON_VALUE ...]

EVAL_JSON is the main `tomp eval --json` output (Table 1, Ruckig, warm start, outside queries).
--topp takes the `topp` block of a separate `tomp eval --topp` run (usually on fewer queries, since
the jerk-limited TOPP-RA takes about a second per query), records its query count and copies its
per-query `topp_*` fields onto the same (first) queries. --sweep takes a `tomp sweep --out` file as
the `active_learning` block (what `tomp eval --sweep` copies, for a sweep run after the eval). --carry
copies keys from an earlier experiment JSON (an active-learning sweep that was not rerun, for
instance), --attach adds a whole JSON file a command wrote as one key (the `utilisation` example's
output, say) and --set adds literal JSON values (`model={"dmp_basis": 40, ...}`).
Every value comes from a file a command wrote; nothing is typed in by hand except --set's labels.
"""
import json
import os
import subprocess
import sys


def written_by():
    """The tomp version (the workspace's Cargo.toml) and the commit of the checkout that ran this."""
    root = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
    version = None
    with open(os.path.join(root, "Cargo.toml")) as f:
        for line in f:
            if line.startswith("version"):
                version = line.split("=", 1)[1].strip().strip('"')
                break
    try:
        commit = subprocess.run(["git", "-C", root, "rev-parse", "HEAD"], capture_output=True, text=True,
                                check=True).stdout.strip()
    except (OSError, subprocess.CalledProcessError):
        commit = None
    return {"version": version, "commit": commit}


def main(argv):
    if not argv or argv[0].startswith("--"):
        sys.exit(__doc__)
    src, rest = argv[0], argv[1:]
    out, topp, sweep, carries, attaches, sets = None, None, None, [], [], []
    i = 0
    while i < len(rest):
        flag = rest[i]
        if i + 1 >= len(rest):
            sys.exit(f"{flag} needs a value")
        val = rest[i + 1]
        if flag == "--out":
            out = val
        elif flag == "--topp":
            topp = val
        elif flag == "--sweep":
            sweep = val
        elif flag == "--carry":
            carries.append(val)
        elif flag == "--attach":
            attaches.append(val)
        elif flag == "--set":
            sets.append(val)
        else:
            sys.exit(f"unknown flag {flag}")
        i += 2
    if out is None:
        sys.exit("--out is required")
    with open(src) as f:
        doc = json.load(f)
    if topp is not None:
        with open(topp) as f:
            t = json.load(f)
        if "topp" not in t:
            sys.exit(f"{topp}: no `topp` block (was it run with --topp?)")
        block = dict(t["topp"])
        block["test_queries"] = t["test_queries"]
        block["note"] = (
            f"first {t['test_queries']} test queries of a separate "
            f"`tomp eval --test-queries {t['test_queries']} --topp` run on the same model"
        )
        doc["topp"] = block
        # The per-query TOPP-RA fields (the figures' series) of those first queries.
        for i, (q, tq) in enumerate(zip(doc["queries"], t["queries"])):
            if q["x"] != tq["x"]:
                sys.exit(f"{topp}: query {i} is not the same query as in {src}")
            for k, v in tq.items():
                if k.startswith("topp_"):
                    q[k] = v
    if sweep is not None:
        with open(sweep) as f:
            doc["active_learning"] = json.load(f)
    for c in carries:
        path, _, keys = c.partition(":")
        with open(path) as f:
            old = json.load(f)
        for k in filter(None, keys.split(",")):
            if k not in old:
                sys.exit(f"{path}: no key `{k}` to carry")
            doc[k] = old[k]
    for a in attaches:
        k, _, path = a.partition("=")
        with open(path) as f:
            doc[k] = json.load(f)
    for s in sets:
        k, _, v = s.partition("=")
        try:
            doc[k] = json.loads(v)
        except json.JSONDecodeError as e:
            sys.exit(f"--set {k}: not JSON ({e})")
    doc["written_by"] = written_by()
    with open(out, "w") as f:
        json.dump(doc, f, indent=1)
        f.write("\n")
    print(f"wrote {out}")


if __name__ == "__main__":
    main(sys.argv[1:])
