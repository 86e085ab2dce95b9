#!/usr/bin/python3
"""Markdown table of the issue-5 benchmarks from the files bench/run_all.sh writes.

  /usr/bin/python3 tools/bench_table.py OUT_DIR

Reads OUT_DIR/<name>.json (Google Benchmark, --benchmark_report_aggregates_only: the median aggregate of each
benchmark is used), OUT_DIR/sklearn.json (tools/sklearn_em_baseline.py --json) and OUT_DIR/train_*.time
(/usr/bin/time -v). Prints every median with its counters, then the issue's targets with the value measured in
this run and the ratio to each peer measured in the same run.
"""
import glob
import json
import os
import re
import sys

UNIT_US = {"ns": 1e-3, "us": 1.0, "ms": 1e3, "s": 1e6}
STANDARD_KEYS = {"name", "family_index", "per_family_instance_index", "run_name", "run_type", "repetitions",
                 "threads", "aggregate_name", "aggregate_unit", "iterations", "real_time", "cpu_time",
                 "time_unit", "repetition_index", "label", "error_occurred", "error_message"}


def load_medians(out):
    """{benchmark run_name: {"cpu_us", "real_us", counters...}} over all JSON files of OUT."""
    medians, context = {}, None
    for path in sorted(glob.glob(os.path.join(out, "*.json"))):
        if os.path.basename(path).startswith("sklearn") or path.endswith(("_init.json", "_ll.json")):
            continue
        with open(path) as f:
            data = json.load(f)
        context = context or data.get("context")
        for b in data.get("benchmarks", []):
            single = b.get("run_type") == "iteration" and b.get("repetitions", 1) <= 1
            if b.get("aggregate_name") != "median" and not single:
                continue
            scale = UNIT_US[b.get("time_unit", "ns")]
            row = {"cpu_us": b["cpu_time"] * scale, "real_us": b["real_time"] * scale,
                   "file": os.path.basename(path)[:-5]}
            row.update({k: v for k, v in b.items() if k not in STANDARD_KEYS and isinstance(v, (int, float))})
            medians[b.get("run_name", b["name"])] = row
    return medians, context


def load_time(path):
    """wall seconds and peak RSS (MB) from a /usr/bin/time -v log."""
    text = open(path).read()
    rss = re.search(r"Maximum resident set size \(kbytes\): (\d+)", text)
    wall = re.search(r"Elapsed \(wall clock\) time \(h:mm:ss or m:ss\): ([\d:.]+)", text)
    seconds = 0.0
    if wall:
        for part in wall.group(1).split(":"):
            seconds = seconds * 60 + float(part)
    return seconds, (int(rss.group(1)) / 1024.0 if rss else float("nan"))


def fmt_us(v):
    if v >= 1e6:
        return f"{v / 1e6:.3g} s"
    if v >= 1e3:
        return f"{v / 1e3:.3g} ms"
    return f"{v:.3g} µs"


def main():
    out = sys.argv[1] if len(sys.argv) > 1 else "out/bench"
    medians, context = load_medians(out)
    lines = []
    if context:
        lines.append(f"Machine: {context.get('num_cpus')} CPUs at {context.get('mhz_per_cpu')} MHz, "
                     f"{context.get('date', '')}; Google Benchmark library built as {context.get('library_build_type', '?')} (the code under test is Release).")
        clock = next((r.get("GHz") for n, r in medians.items() if n.startswith("BM_EffectiveClock")), None)
        if clock:
            lines.append(f"Effective clock during the run (BM_EffectiveClock, dependent integer multiplies): {clock:.2f} GHz "
                         "(the MHz above is the nominal frequency).")
        lines.append("")
    lines.append("| benchmark | median time (CPU; wall for `real_time` rows) | counters (medians) |")
    lines.append("|---|---|---|")
    for name, row in medians.items():
        counters = ", ".join(f"{k} {v:.4g}" for k, v in row.items() if k not in ("cpu_us", "real_us", "file"))
        shown = row["real_us"] if name.endswith("/real_time") else row["cpu_us"]
        lines.append(f"| `{name}` | {fmt_us(shown)} | {counters} |")
    for file, threads, ours_name in (("sklearn.json", "NumPy BLAS on all cores", "threads:0"),
                                     ("sklearn_1thread.json", "one thread", "threads:1")):
        sk_path = os.path.join(out, file)
        if not os.path.exists(sk_path):
            continue
        sk = json.load(open(sk_path))
        ours = [r for n, r in medians.items() if n.startswith(f"BM_EmIteration/n:1000000/d:4/{ours_name}")]
        ratio = f"{sk['iteration_median_s'] * 1e6 / ours[0]['real_us']:.1f}x" if ours else "n/a"
        lines.append(f"| scikit-learn GaussianMixture ({threads}), one EM iteration, 10^6 x 4-D x {sk['components']} | "
                     f"{fmt_us(sk['iteration_median_s'] * 1e6)} | ours ({ours_name}) is {ratio} faster; "
                     f"log-likelihood after 10 iterations differs by {sk['ll_max_difference']:.2e} |")
    for path in sorted(glob.glob(os.path.join(out, "train_*.time"))):
        seconds, rss = load_time(path)
        name = os.path.basename(path)[:-5]
        lines.append(f"| `gaitsynth-train` {name[6:]} | {seconds:.2f} s wall | peak RSS {rss:.0f} MB |")
    print("\n".join(lines))


if __name__ == "__main__":
    main()
