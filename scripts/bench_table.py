#!/usr/bin/env python3
"""Runs build/bin/rmc_bench_dynamics once and prints the README's Markdown tables (medians, ns per call).

    python3 scripts/bench_table.py [--repetitions 10] [--min-time 0.1] [--time cpu|real] [--json out.json]
    python3 scripts/bench_table.py --from-json out.json       # tables of a saved run, nothing is run

Every repetition of every benchmark runs in random order across the whole run
(--benchmark_enable_random_interleaving), so a noisy second of the shared machine hits all benchmarks alike, and
every ratio is a ratio of medians taken from this one run.

When the binary was configured with -DRMC_PINOCCHIO_SOURCE=<Pinocchio source tree> it also holds Pinocchio's
algorithms (BM_Pin<Algorithm>/<robot>, bench/bench_pinocchio.cpp); the script then prints the direct speed-ups
Pinocchio median / rmc median per robot and algorithm.
"""
import argparse
import json
import subprocess
import sys

ROBOTS = ["panda", "ur5", "iiwa14", "puma560", "planar2"]
CHAINS = ["chain2", "chain4", "chain8", "chain16", "chain32", "chain64"]
ALGORITHMS = ["Rnea", "NonlinearEffects", "Gravity", "Crba", "CholeskyFactorSolve", "CoriolisMatrix",
              "MassMatrixDerivative", "Aba", "Regressor", "SlotineLiTorque", "RegressorTransposeTimes",
              "MomentumAndCoriolisTranspose", "KineticEnergy", "ForwardKinematics", "FrameJacobian",
              "KdlRnea", "KdlMassMatrix", "KdlCoriolis", "KdlGravity"]
# rmc algorithms that Pinocchio has under the same benchmark name (BM_Pin<name>); the first five are the goals.
PINOCCHIO = ["Rnea", "Crba", "Gravity", "Aba", "CoriolisMatrix", "NonlinearEffects", "Regressor", "KineticEnergy",
             "ForwardKinematics"]
PINOCCHIO_ROBOTS = ["panda", "ur5", "iiwa14", "puma560"]


def run_benchmarks(args):
    command = [args.binary, f"--benchmark_repetitions={args.repetitions}", "--benchmark_report_aggregates_only=true",
               f"--benchmark_min_time={args.min_time}", "--benchmark_format=json",
               "--benchmark_enable_random_interleaving=true"]
    if args.filter:
        command.append(f"--benchmark_filter={args.filter}")
    print("running: " + " ".join(command), file=sys.stderr)
    raw = subprocess.run(command, check=True, capture_output=True, text=True).stdout
    if args.json:
        with open(args.json, "w") as f:
            f.write(raw)
    return json.loads(raw)


def to_ns(value, unit):
    return value * {"ns": 1.0, "us": 1e3, "ms": 1e6, "s": 1e9}[unit]


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("--binary", default="build/bin/rmc_bench_dynamics")
    parser.add_argument("--repetitions", type=int, default=10)
    parser.add_argument("--min-time", type=float, default=0.1)
    parser.add_argument("--filter", help="--benchmark_filter regex (default: every benchmark)")
    parser.add_argument("--time", choices=["cpu", "real"], default="cpu",
                        help="cpu: the thread's CPU time (default; robust to other processes sharing the cores); "
                             "real: wall-clock time")
    parser.add_argument("--json", help="also keep the raw Google Benchmark JSON here")
    parser.add_argument("--from-json", help="print the tables of a saved JSON run instead of running")
    args = parser.parse_args()
    if args.from_json:
        with open(args.from_json) as f:
            report = json.load(f)
    else:
        report = run_benchmarks(args)
    key = "cpu_time" if args.time == "cpu" else "real_time"
    median, cv, repetitions = {}, {}, 0
    for b in report["benchmarks"]:
        name = b["run_name"][3:]
        if "/" not in name:
            continue
        algorithm, robot = name.split("/")
        if b.get("aggregate_name") == "median":
            median[(algorithm, robot)] = to_ns(b[key], b["time_unit"])
            repetitions = max(repetitions, b.get("repetitions", 0))
        elif b.get("aggregate_name") == "cv":
            cv[(algorithm, robot)] = b[key]   # a ratio, no unit

    def row(cells):
        return "| " + " | ".join(cells) + " |"

    context = report.get("context", {})
    print(f"{context.get('date', '')}, {context.get('num_cpus', '?')} CPUs, {repetitions} repetitions, "
          f"{args.time} time, medians in ns per call")
    for title, robots in (("Robots", ROBOTS), ("Random chains", CHAINS)):
        algorithms = [a for a in ALGORITHMS if any((a, r) in median for r in robots)]
        if not algorithms:
            continue
        print(f"\n**{title}** (median ns per call)\n")
        print(row(["algorithm"] + robots))
        print(row(["---"] * (len(robots) + 1)))
        for algorithm in algorithms:
            cells = [f"{median[(algorithm, r)]:.0f}" if (algorithm, r) in median else "" for r in robots]
            print(row([algorithm] + cells))

    pin_robots = [r for r in PINOCCHIO_ROBOTS if ("PinRnea", r) in median]
    if pin_robots:
        print("\n**rmc against Pinocchio, measured in the same run** (speed-up = Pinocchio median / rmc median;"
              " rmc / Pinocchio ns)\n")
        print(row(["algorithm"] + pin_robots))
        print(row(["---"] * (len(pin_robots) + 1)))
        for algorithm in PINOCCHIO:
            cells = []
            for r in pin_robots:
                ours, theirs = median.get((algorithm, r)), median.get(("Pin" + algorithm, r))
                cells.append(f"**{theirs / ours:.2f}x** ({ours:.0f} / {theirs:.0f})" if ours and theirs else "")
            if any(cells):
                print(row([algorithm] + cells))
        pin_chains = [c for c in CHAINS if ("PinRnea", c) in median]
        if pin_chains:
            print("\n**Random chains against Pinocchio** (speed-up = Pinocchio median / rmc median)\n")
            print(row(["algorithm"] + pin_chains))
            print(row(["---"] * (len(pin_chains) + 1)))
            for algorithm in PINOCCHIO:
                cells = []
                for c in pin_chains:
                    ours, theirs = median.get((algorithm, c)), median.get(("Pin" + algorithm, c))
                    cells.append(f"{theirs / ours:.2f}x" if ours and theirs else "")
                if any(cells):
                    print(row([algorithm] + cells))

    ratios = [f"{r} {median[('Regressor', r)] / median[('Rnea', r)]:.2f}" for r in ROBOTS[:4]
              if ("Regressor", r) in median and ("Rnea", r) in median]
    if ratios:
        print("\nRegressor / RNEA (same robot, same run): " + ", ".join(ratios))
    if cv:
        worst = max(cv.items(), key=lambda item: item[1])
        values = sorted(cv.values())
        print(f"Noise: coefficient of variation over the repetitions, median {values[len(values) // 2]:.1%}, "
              f"worst {worst[1]:.1%} (BM_{worst[0][0]}/{worst[0][1]})")
    return 0


if __name__ == "__main__":
    sys.exit(main())
