#!/usr/bin/env python3
"""Runs `rmc sim` for every registered scheme on one scenario with both plant engines (`plant.engine=rmc` and
`plant.engine=mujoco`, docs/sim.md "Plant engines") and writes

  docs/engines_panda_payload.png   tracking error |q_d - q| per scheme on each engine, side by side, and the
                                   difference of the two runs so far, max over [0, t] and i of |q_rmc,i - q_mujoco,i|
  docs/engines_panda_payload.md    table: rms and max tracking error per scheme on each engine, and the largest
                                   difference of the joint angles between the engines
  docs/engines_panda_payload.csv   the same table as CSV

With --each-scenario it also tabulates every config/scenarios/<robot>_<scheme>.yaml of the given robots
(default panda and planar2; MuJoCo rejects the PUMA 560 URDF) into <out-prefix>_each.md.

Usage: python3 scripts/plot_engines.py [--rmc build/bin/rmc] [--scenario config/scenarios/panda_payload_multisine.yaml]
                                       [--schemes pd,pid,...] [--set key=value ...] [--out-prefix docs/engines_panda_payload]
                                       [--each-scenario] [--robots panda,planar2]
Needs matplotlib (Debian: python3-matplotlib). If the python3 on PATH lacks it, the script re-runs itself with
/usr/bin/python3.
"""
import argparse
import csv
import math
import os
import subprocess
import sys
import tempfile

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from plot_schemes import ROOT, plt, read_run, registered_schemes  # noqa: E402  (also loads matplotlib)

ENGINES = ("rmc", "mujoco")


def read_states(path):
    """Joint angles per row, for the difference between the engines."""
    with open(path, newline="") as f:
        reader = csv.reader(f)
        header = next(reader)
        columns = [i for i, name in enumerate(header) if name.startswith("q.") and name[2:].isdigit()]
        return [[float(row[i]) for i in columns] for row in reader]


def run_sim(rmc, scenario, sets, out):
    command = [rmc, "sim", scenario, "--out", out]
    for s in sets:
        command += ["--set", s]
    run = subprocess.run(command, capture_output=True, text=True)
    if run.returncode != 0:
        return " ".join(line.strip() for line in run.stderr.splitlines() if "warning" not in line)
    return None


def rms(values):
    return math.sqrt(sum(x * x for x in values) / len(values)) if values else math.nan


def compare(rmc, scenario, sets, tmp, tag):
    """Both engines on one scenario: per engine (t, error) and the per-step difference of q, or an error text."""
    result = {"curves": {}, "failed": {}}
    states = {}
    for engine in ENGINES:
        out = os.path.join(tmp, f"{tag}.{engine}.csv")
        failure = run_sim(rmc, scenario, sets + ["plant.engine=" + engine], out)
        if failure:
            result["failed"][engine] = failure
            continue
        t, error, _, _ = read_run(out)
        result["curves"][engine] = (t, error)
        states[engine] = read_states(out)
    if len(states) == 2:
        result["difference"] = [max(abs(a - b) for a, b in zip(ra, rb)) for ra, rb in zip(states["rmc"], states["mujoco"])]
    return result


def row_of(name, result, key="scheme"):
    row = {key: name}
    for engine in ENGINES:
        if engine in result["failed"]:
            row[f"{engine}_rms_rad"] = row[f"{engine}_max_rad"] = "failed"
            continue
        _, error = result["curves"][engine]
        finite = all(math.isfinite(e) for e in error)
        row[f"{engine}_rms_rad"] = rms(error) if finite else math.inf
        row[f"{engine}_max_rad"] = max(error) if finite else math.inf
    difference = result.get("difference")
    row["max_q_difference_rad"] = max(difference) if difference else "-"
    return row


def write_table(rows, prefix, first_column="scheme"):
    keys = [first_column, "rmc_rms_rad", "mujoco_rms_rad", "rmc_max_rad", "mujoco_max_rad", "max_q_difference_rad"]
    with open(prefix + ".csv", "w", newline="") as f:
        writer = csv.DictWriter(f, fieldnames=keys, restval="", extrasaction="ignore")
        writer.writeheader()
        for row in rows:
            writer.writerow(row)
    fmt = lambda v: f"{v:.4g}" if isinstance(v, float) else str(v)
    titles = [first_column, "rms, rmc [rad]", "rms, mujoco [rad]", "max, rmc [rad]", "max, mujoco [rad]",
              "max \\|q_rmc − q_mujoco\\| [rad]"]
    with open(prefix + ".md", "w") as f:
        f.write("| " + " | ".join(titles) + " |\n|" + "---|" * len(keys) + "\n")
        for row in rows:
            f.write("| " + " | ".join(fmt(row.get(k, "")) for k in keys) + " |\n")


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--rmc", default=os.path.join(ROOT, "build", "bin", "rmc"))
    parser.add_argument("--scenario", default=os.path.join(ROOT, "config", "scenarios", "panda_payload_multisine.yaml"))
    parser.add_argument("--schemes", default="", help="comma-separated ids (default: every registered scheme)")
    parser.add_argument("--set", action="append", default=[], help="extra --set for every run, e.g. duration_s=3")
    parser.add_argument("--out-prefix", default=os.path.join(ROOT, "docs", "engines_panda_payload"))
    parser.add_argument("--each-scenario", action="store_true", help="also tabulate <robot>_<scheme>.yaml")
    parser.add_argument("--robots", default="panda,planar2", help="robots of --each-scenario")
    args = parser.parse_args()

    schemes = [s for s in args.schemes.split(",") if s] or registered_schemes(args.rmc)
    if not schemes:
        sys.exit("plot_engines.py: no schemes registered in " + args.rmc)
    rows, results = [], {}
    with tempfile.TemporaryDirectory() as tmp:
        for scheme in schemes:
            result = compare(args.rmc, args.scenario, ["controller.scheme=" + scheme] + args.set, tmp, scheme)
            for engine, failure in result["failed"].items():
                print(f"{scheme} on {engine}: FAILED: {failure}", file=sys.stderr)
            results[scheme] = result
            rows.append(row_of(scheme, result))
            print("  ".join(f"{k} {v:.3e}" if isinstance(v, float) else f"{v}" for k, v in rows[-1].items()))
        each_rows = []
        if args.each_scenario:
            for robot in [r for r in args.robots.split(",") if r]:
                for scheme in schemes:
                    path = os.path.join(ROOT, "config", "scenarios", f"{robot}_{scheme}.yaml")
                    if not os.path.exists(path):
                        continue
                    result = compare(args.rmc, path, list(args.set), tmp, f"{robot}_{scheme}")
                    each_rows.append(row_of(f"{robot}_{scheme}", result, key="scenario"))
                    print("  ".join(f"{v:.3e}" if isinstance(v, float) else f"{v}" for v in each_rows[-1].values()))

    # Figure: |e(t)| per scheme on each engine (same colours and axes), and the engines' difference.
    fig, axes = plt.subplots(1, 3, figsize=(17, 6.2), sharex=True)
    axes[1].sharey(axes[0])
    colors = plt.get_cmap("tab10").colors
    styles = ["-", "--", ":"]
    lowest = math.inf
    for i, scheme in enumerate(schemes):
        style = dict(color=colors[i % len(colors)], linestyle=styles[(i // 10) % len(styles)], linewidth=1.3)
        for ax, engine in zip(axes[:2], ENGINES):
            if engine not in results[scheme]["curves"]:
                continue
            t, error = results[scheme]["curves"][engine]
            y = [min(max(e, 1e-12), 1e3) for e in error]
            lowest = min([lowest] + [e for ti, e in zip(t, y) if ti >= 0.05])
            ax.semilogy(t, y, label=scheme, **style)
        difference = results[scheme].get("difference")
        if difference:
            t = results[scheme]["curves"]["rmc"][0]
            running, largest = [], 0.0
            for d in difference:
                largest = max(largest, d)
                running.append(max(largest, 1e-18))
            axes[2].semilogy(t, running, label=scheme, **style)
    for ax, engine in zip(axes[:2], ENGINES):
        if math.isfinite(lowest):
            ax.set_ylim(bottom=max(lowest / 3.0, 1e-9))
        ax.set_title(f"plant.engine: {engine}")
        ax.set_ylabel("tracking error |q_d - q| [rad]")
    axes[2].set_title("difference of the two runs so far (0 drawn at 1e-18)")
    axes[2].set_ylabel("max over [0, t] and i of |q_rmc,i - q_mujoco,i| [rad]")
    axes[2].set_ylim(1e-18, 1.0)
    for ax in axes:
        ax.set_xlabel("t [s]")
        ax.grid(True, which="both", alpha=0.3)
    axes[2].legend(loc="center left", bbox_to_anchor=(1.01, 0.5), fontsize=9)
    fig.suptitle(f"{os.path.basename(args.scenario)}: every scheme with its default gains on both plant engines")
    fig.tight_layout()
    png = args.out_prefix + ".png"
    os.makedirs(os.path.dirname(png), exist_ok=True)
    fig.savefig(png, dpi=100)
    print("wrote " + png)
    write_table(rows, args.out_prefix)
    print("wrote " + args.out_prefix + ".csv and .md")
    if each_rows:
        write_table(each_rows, args.out_prefix + "_each", first_column="scenario")
        print("wrote " + args.out_prefix + "_each.csv and .md")


if __name__ == "__main__":
    main()
