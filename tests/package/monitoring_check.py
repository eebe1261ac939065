#!/usr/bin/python3
"""The monitoring files nightsky ships (grafana/nightsky.json, prometheus/nightsky.rules.yml):
every query names only metrics nightskyd exports, and every exported metric is documented.

The exported families are the names src/lib/pipeline/prometheus_text.cpp can write (the string
literals it passes as a family name), so a metric renamed or removed there fails here.

usage: monitoring_check.py SOURCE_DIR dashboard   the dashboard: valid JSON, every panel query
                                                  names metrics that exist, the panels the
                                                  dashboard must have
       monitoring_check.py SOURCE_DIR rules PROMTOOL   promtool check rules (exit 77: skipped
                                                  when promtool is not installed), and the
                                                  rules' metrics exist
Prints one line per problem and exits 1 if there is any.
"""
import json
import os
import re
import shutil
import subprocess
import sys

METRIC = re.compile(r"\b(nightsky_[a-z_]+)\b")
# Functions, keywords and labels that look like names but are not metrics.
NOT_METRICS = {"nightsky_"}


def exported(source_dir):
    with open(os.path.join(source_dir, "src/lib/pipeline/prometheus_text.cpp"),
              encoding="utf-8") as f:
        text = f.read()
    return set(re.findall(r'"(nightsky_[a-z_]+)"', text))


def documented(source_dir):
    with open(os.path.join(source_dir, "docs/monitoring.md"), encoding="utf-8") as f:
        return set(re.findall(r"^\| `(nightsky_[a-z_]+)`", f.read(), re.M))


def metrics_in(expr):
    return {m for m in METRIC.findall(expr) if m not in NOT_METRICS}


def check_common(source_dir, problems):
    names = exported(source_dir)
    if len(names) < 10:
        problems.append(f"only {len(names)} families found in prometheus_text.cpp: {sorted(names)}")
    docs = documented(source_dir)
    for n in sorted(names - docs):
        problems.append(f"{n} is exported but not in docs/monitoring.md's table")
    for n in sorted(docs - names):
        problems.append(f"{n} is in docs/monitoring.md's table but not exported")
    return names


def check_dashboard(source_dir):
    problems = []
    names = check_common(source_dir, problems)
    path = os.path.join(source_dir, "grafana/nightsky.json")
    try:
        with open(path, encoding="utf-8") as f:
            dash = json.load(f)
    except (OSError, ValueError) as e:
        print(f"{path}: {e}")
        return 1
    queries = []
    for p in dash.get("panels", []):
        targets = p.get("targets", [])
        if not targets:
            problems.append(f"panel {p.get('title')!r} has no query")
        for t in targets:
            expr = t.get("expr", "")
            queries.append(expr)
            used = metrics_in(expr)
            if not used:
                problems.append(f"panel {p.get('title')!r}: query {expr!r} names no nightsky metric")
            for m in sorted(used - names):
                problems.append(f"panel {p.get('title')!r}: {m} is not a metric nightsky exports")
    for v in dash.get("templating", {}).get("list", []):
        q = v.get("query")
        q = q.get("query", "") if isinstance(q, dict) else (q or "")
        for m in sorted(metrics_in(q) - names):
            problems.append(f"variable {v.get('name')!r}: {m} is not a metric nightsky exports")
    # What issue 22 asks of the dashboard: each of these is queried by some panel.
    for want in ("nightsky_samples_total", "nightsky_error_std_arcsec", "nightsky_spec_std_arcsec",
                 "nightsky_verdict", "nightsky_clock_estimated_error_seconds",
                 "nightsky_clock_synchronised", "nightsky_device_connected",
                 "nightsky_last_sample_timestamp_seconds", "nightsky_link_reconnects_total",
                 "nightsky_link_bad_frames_total"):
        if not any(want in metrics_in(q) for q in queries):
            problems.append(f"no panel queries {want}")
    for p in problems:
        print(p)
    if problems:
        return 1
    print(f"ok {len(dash['panels'])} panels, {len(queries)} queries, {len(names)} families")
    return 0


def check_rules(source_dir, promtool):
    problems = []
    names = check_common(source_dir, problems)
    path = os.path.join(source_dir, "prometheus/nightsky.rules.yml")
    with open(path, encoding="utf-8") as f:
        text = f.read()
    exprs = re.findall(r"^\s*expr:\s*(>\s*\n(?:\s{10,}.*\n)+|.*)$", text, re.M)
    if len(exprs) < 5:
        problems.append(f"only {len(exprs)} rules found in {path}")
    for e in exprs:
        for m in sorted(metrics_in(e) - names):
            problems.append(f"rule {e.strip()!r}: {m} is not a metric nightsky exports")
    if not promtool or shutil.which(promtool) is None:
        for p in problems:
            print(p)
        print("SKIP: promtool not installed (Debian package prometheus; tools/install-deps.sh)")
        return 1 if problems else 77
    r = subprocess.run([promtool, "check", "rules", path], capture_output=True, text=True)
    print(r.stdout + r.stderr, end="")
    if r.returncode != 0:
        problems.append(f"promtool check rules exited {r.returncode}")
    m = re.search(r"SUCCESS: (\d+) rules found", r.stdout)
    if not m or int(m.group(1)) != len(exprs):
        problems.append(f"promtool did not find the {len(exprs)} rules: {r.stdout!r}")
    for p in problems:
        print(p)
    return 1 if problems else 0


if __name__ == "__main__":
    if len(sys.argv) >= 3 and sys.argv[2] == "dashboard":
        sys.exit(check_dashboard(sys.argv[1]))
    if len(sys.argv) >= 3 and sys.argv[2] == "rules":
        sys.exit(check_rules(sys.argv[1], sys.argv[3] if len(sys.argv) > 3 else "promtool"))
    print(__doc__)
    sys.exit(64)
