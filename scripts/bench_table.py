#!/usr/bin/env python3
"""Markdown table from Google Benchmark JSON (medians): name, MLUPS, GB/s, ceiling, roofline,
and any other counters. Usage: scripts/bench_table.py FILE.json [FILE.json ...]"""
import json
import sys

skip = {"name", "run_name", "run_type", "repetitions", "repetition_index", "threads", "iterations",
        "real_time", "cpu_time", "time_unit", "aggregate_name", "aggregate_unit", "family_index",
        "per_family_instance_index"}
rows = []
for path in sys.argv[1:]:
    for b in json.load(open(path))["benchmarks"]:
        if b.get("run_type") == "aggregate" and b.get("aggregate_name") != "median":
            continue
        name = b["run_name"].replace("/min_time:0.500", "").replace("/min_time:2.000", "").replace("/real_time", "")
        counters = {k: v for k, v in b.items() if k not in skip and isinstance(v, (int, float))}
        cv = None
        rows.append((name, counters))
keys = []
for _, c in rows:
    for k in c:
        if k not in keys:
            keys.append(k)
print("| benchmark | " + " | ".join(keys) + " |")
print("| --- |" + " --- |" * len(keys))
for name, c in rows:
    cells = []
    for k in keys:
        v = c.get(k)
        cells.append("" if v is None else (f"{v:.3f}" if abs(v) < 10 else f"{v:.1f}"))
    print(f"| {name} | " + " | ".join(cells) + " |")
