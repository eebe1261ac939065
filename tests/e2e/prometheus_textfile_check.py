#!/usr/bin/python3
"""Reads nightskyd's Prometheus textfile with a real exposition-format parser (Debian's
python3-prometheus-client, prometheus_client.parser) and compares every value with the
stats.json written from the same document. Used by tests/e2e/prometheus_export_test.cpp.

usage: prometheus_textfile_check.py TEXTFILE STATS_JSON VERSION (nightsky_build_info's)
Prints one line per mismatch and exits 1 if there is any; prints "ok N samples" and exits 0.
"""
import datetime
import json
import sys

from prometheus_client.parser import text_string_to_metric_families

VERDICT = {"pass": 1, "inconclusive": 0, "fail": -1}


def main(textfile, stats_path, stats_version):
    with open(textfile, encoding="utf-8") as f:
        text = f.read()
    with open(stats_path, encoding="utf-8") as f:
        stats = json.load(f)

    families = {}
    for fam in text_string_to_metric_families(text):
        families[fam.name] = fam
    problems = []

    def expect(what, got, want):
        if got != want:
            problems.append(f"{what}: textfile {got!r}, stats.json {want!r}")

    # Every family has its HELP and TYPE (the parser keeps them).
    want_types = {
        "nightsky_samples": "counter",  # the parser names a counter without its _total
        "nightsky_error_std_arcsec": "gauge",
        "nightsky_verdict": "gauge",
        "nightsky_clock_synchronised": "gauge",
        "nightsky_device_connected": "gauge",
        "nightsky_last_sample_age_seconds": "gauge",
        "nightsky_last_sample_timestamp_seconds": "gauge",
        "nightsky_tracker_info": "gauge",
        "nightsky_link_bad_frames": "counter",
        "nightsky_link_reconnects": "counter",
        "nightsky_device_losses": "counter",
        "nightsky_capture_write_errors": "counter",
        "nightsky_capture_dropped_records": "counter",
        "nightsky_build_info": "gauge",
        "nightsky_spec_std_arcsec": "gauge",
    }
    for name, typ in want_types.items():
        fam = families.get(name)
        if fam is None:
            problems.append(f"family {name} missing")
            continue
        expect(f"{name} type", fam.type, typ)
        if not fam.documentation:
            problems.append(f"{name}: no HELP text")

    def values(name):
        fam = families.get(name)
        return [] if fam is None else fam.samples

    n = 0
    samples = {s.labels["result"]: s.value for s in values("nightsky_samples")
               if s.name == "nightsky_samples_total"}
    want = {"accepted": stats["samples"]["accepted"], **stats["samples"]["rejected"]}
    expect("nightsky_samples_total results", sorted(samples), sorted(want))
    for k, v in want.items():
        expect(f"nightsky_samples_total{{result={k}}}", samples.get(k), float(v))
        n += 1
    if stats["samples"]["accepted"] < 2:
        problems.append("fewer than 2 accepted samples: nothing to compare the errors with")

    stds = {(s.labels["axis"], s.labels["window"]): s.value
            for s in values("nightsky_error_std_arcsec")}
    blocks = {"night": stats["error_arcsec"]}
    for name, w in stats["windows"].items():
        blocks[name] = w["error_arcsec"]
    want_stds = {}
    for window, block in blocks.items():
        for axis in "xyz":
            if block[axis]["std"] is not None:
                want_stds[(axis, window)] = block[axis]["std"]
    expect("nightsky_error_std_arcsec series", sorted(stds), sorted(want_stds))
    for key, v in want_stds.items():
        expect(f"nightsky_error_std_arcsec{key}", stds.get(key), v)  # exact: shortest decimal
        n += 1

    verdicts = {s.labels["axis"]: s.value for s in values("nightsky_verdict")}
    for axis in "xyz":
        result = stats["verdict"][axis]["result"]
        expect(f"nightsky_verdict{{axis={axis}}}", verdicts.get(axis),
               float(VERDICT[result]) if result in VERDICT else None)
        n += 1

    def single(name):
        s = values(name)
        return s[0].value if len(s) == 1 else None

    sync = stats["clock"]["synchronised"]
    expect("nightsky_clock_synchronised", single("nightsky_clock_synchronised"),
           None if sync is None else float(sync))
    expect("nightsky_device_connected", single("nightsky_device_connected"),
           float(stats["daemon"]["device_open"]))
    last = datetime.datetime.strptime(stats["last_utc"], "%Y-%m-%dT%H:%M:%S.%fZ")
    last = last.replace(tzinfo=datetime.timezone.utc).timestamp()
    ts = single("nightsky_last_sample_timestamp_seconds")
    if ts is None or abs(ts - last) > 1e-3:
        problems.append(f"nightsky_last_sample_timestamp_seconds: {ts!r}, last_utc {last!r}")
    age = single("nightsky_last_sample_age_seconds")
    if age is None or not 0.0 <= age < 60.0:
        problems.append(f"nightsky_last_sample_age_seconds: {age!r}")
    info = values("nightsky_tracker_info")
    expect("nightsky_tracker_info ident", info[0].labels.get("ident") if info else None,
           stats["tracker"]["ident"])
    n += 5

    # The clock's estimated error (absent until the first clock check), the link and capture
    # faults of the daemon's block, the build.
    est = stats["clock"].get("esterror_s")
    expect("nightsky_clock_estimated_error_seconds",
           single("nightsky_clock_estimated_error_seconds"),
           None if est is None else float(est))
    for metric, block, key in (("nightsky_link_bad_frames", "link", "bad_frames"),
                               ("nightsky_link_reconnects", "daemon", "reconnects"),
                               ("nightsky_device_losses", "daemon", "device_losses"),
                               ("nightsky_capture_write_errors", "daemon", "capture_write_errors"),
                               ("nightsky_capture_dropped_records", "daemon",
                                "capture_dropped_records")):
        got = [s.value for s in values(metric) if s.name == metric + "_total"]
        expect(metric + "_total", got[0] if len(got) == 1 else None,
               float(stats[block][key]))
    specs = {s.labels["axis"]: s.value for s in values("nightsky_spec_std_arcsec")}
    expect("nightsky_spec_std_arcsec", specs,
           {a: float(v) for a, v in stats["verdict"]["spec_1sigma_arcsec"].items()})
    build = values("nightsky_build_info")
    expect("nightsky_build_info version", build[0].labels.get("version") if build else None,
           stats_version)
    n += 7

    for p in problems:
        print(p)
    if problems:
        return 1
    print(f"ok {n} samples")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1], sys.argv[2], sys.argv[3]))
