#!/usr/bin/env python3
"""Runs `rmc sim` for every registered scheme on one panda scenario with a payload the controllers do not know
(same trajectory, each scheme's default gains) and writes

  docs/schemes_panda_payload.png   tracking error norm |q_d - q| over time, one line per scheme (log y axis)
  docs/schemes_panda_payload.md    summary table (Markdown), also pasted into docs/sim.md
  docs/schemes_panda_payload.csv   the same table as CSV

Usage: python3 scripts/plot_schemes.py [--rmc build/bin/rmc] [--scenario config/scenarios/panda_payload_multisine.yaml]
                                       [--schemes pd,pid,...] [--set key=value ...] [--out-prefix docs/schemes_panda_payload]
Needs matplotlib (Debian: python3-matplotlib). If the python3 on PATH lacks it, the script re-runs itself with
/usr/bin/python3.
"""
import argparse
import csv
import math
import os
import re
import subprocess
import sys
import tempfile

try:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
except ImportError:
    if os.path.exists("/usr/bin/python3") and os.path.realpath(sys.executable) != os.path.realpath("/usr/bin/python3"):
        os.execv("/usr/bin/python3", ["/usr/bin/python3"] + sys.argv)
    sys.exit("plot_schemes.py: matplotlib is missing (apt-get install -y python3-matplotlib)")

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def registered_schemes(rmc):
    """Scheme ids in chapter order, from the table of `rmc sim --list-schemes`."""
    out = subprocess.run([rmc, "sim", "--list-schemes"], check=True, capture_output=True, text=True).stdout
    overview = out.split("\n#### ")[0]   # the first table; the per-scheme gain tables follow
    return re.findall(r"^\| `([a-z0-9_]+)` \|", overview, flags=re.M)


def read_run(path):
    with open(path, newline="") as f:
        reader = csv.reader(f)
        header = next(reader)
        # Numbers only in the columns read here (safety_state and safety_reason are names).
        rows = list(reader)
    col = {name: i for i, name in enumerate(header)}
    numeric = {i for name, i in col.items() if name not in ("safety_state", "safety_reason")}
    rows = [[float(x) if i in numeric else x for i, x in enumerate(row)] for row in rows]
    n = sum(1 for name in header if name.startswith("q.") and name[2:].isdigit())
    t, error, tau_max, saturated = [], [], [], 0
    for row in rows:
        t.append(row[col["t"]])
        e2 = sum((row[col[f"q_d.{i}"]] - row[col[f"q.{i}"]]) ** 2 for i in range(n))
        error.append(math.sqrt(e2) if math.isfinite(e2) else math.inf)
        tau_max.append(max(abs(row[col[f"tau.{i}"]]) for i in range(n)))
        saturated += int(row[col["saturated"]])
    return t, error, tau_max, saturated


def summarize(t, error, tau_max, saturated, settle_s):
    finite = [e for e in error if math.isfinite(e)]
    late = [e for ti, e in zip(t, error) if ti >= settle_s]
    rms = lambda v: math.sqrt(sum(x * x for x in v) / len(v)) if v else math.nan
    return {
        "final_error_rad": error[-1],
        "max_error_rad": max(error) if len(finite) == len(error) else math.inf,
        "rms_error_rad": rms(error) if len(finite) == len(error) else math.inf,
        f"rms_error_after_{settle_s:g}s_rad": rms(late) if all(math.isfinite(e) for e in late) else math.inf,
        "max_abs_tau_Nm": max(tau_max),
        "saturated_steps": saturated,
        "steps": len(t),
    }


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--rmc", default=os.path.join(ROOT, "build", "bin", "rmc"))
    parser.add_argument("--scenario", default=os.path.join(ROOT, "config", "scenarios", "panda_payload_multisine.yaml"))
    parser.add_argument("--schemes", default="", help="comma-separated ids (default: every registered scheme)")
    parser.add_argument("--set", action="append", default=[], help="extra --set for every run, e.g. duration_s=3")
    parser.add_argument("--out-prefix", default=os.path.join(ROOT, "docs", "schemes_panda_payload"))
    parser.add_argument("--settle-s", type=float, default=1.0, help="the 'after' RMS column starts here [s]")
    args = parser.parse_args()

    schemes = [s for s in args.schemes.split(",") if s] or registered_schemes(args.rmc)
    if not schemes:
        sys.exit("plot_schemes.py: no schemes registered in " + args.rmc)
    results, curves = [], {}
    with tempfile.TemporaryDirectory() as tmp:
        for scheme in schemes:
            out = os.path.join(tmp, scheme + ".csv")
            command = [args.rmc, "sim", args.scenario, "--set", "controller.scheme=" + scheme, "--out", out]
            for s in args.set:
                command += ["--set", s]
            run = subprocess.run(command, capture_output=True, text=True)
            if run.returncode != 0:
                message = " ".join(l.strip() for l in run.stderr.splitlines() if "warning" not in l)
                print(f"{scheme}: FAILED: {message}", file=sys.stderr)
                results.append({"scheme": scheme, "status": "failed: " + message})
                continue
            t, error, tau_max, saturated = read_run(out)
            row = {"scheme": scheme, "status": "ok" if all(math.isfinite(e) for e in error) else "diverged"}
            row.update(summarize(t, error, tau_max, saturated, args.settle_s))
            results.append(row)
            curves[scheme] = (t, error)
            print(f"{scheme:28s} final {row['final_error_rad']:.3e}  max {row['max_error_rad']:.3e}  "
                  f"rms {row['rms_error_rad']:.3e}  saturated {saturated}")

    # Figure: |e(t)| per scheme, log scale; zero errors are drawn at 1e-12.
    fig, ax = plt.subplots(figsize=(11, 6.5))
    colors = plt.get_cmap("tab10").colors
    styles = ["-", "--", ":"]
    lowest = math.inf
    for i, (scheme, (t, error)) in enumerate(curves.items()):
        y = [min(max(e, 1e-12), 1e3) for e in error]
        lowest = min([lowest] + [e for ti, e in zip(t, y) if ti >= 0.05])
        ax.semilogy(t, y, color=colors[i % len(colors)], linestyle=styles[(i // 10) % len(styles)], linewidth=1.4,
                    label=scheme)
    # The runs start on the trajectory (zero error): keep the axis on the part that carries information.
    if math.isfinite(lowest):
        ax.set_ylim(bottom=max(lowest / 3.0, 1e-9))
    ax.set_xlabel("t [s]")
    ax.set_ylabel("tracking error |q_d - q| [rad]")
    ax.set_title("panda, 2 kg payload unknown to the controllers, multi-sine trajectory; each scheme's defaults")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(loc="center left", bbox_to_anchor=(1.01, 0.5), fontsize=9)
    fig.tight_layout()
    png = args.out_prefix + ".png"
    os.makedirs(os.path.dirname(png), exist_ok=True)
    fig.savefig(png, dpi=110)
    print("wrote " + png)

    keys = ["scheme", "status", "final_error_rad", "max_error_rad", "rms_error_rad",
            f"rms_error_after_{args.settle_s:g}s_rad", "max_abs_tau_Nm", "saturated_steps", "steps"]
    with open(args.out_prefix + ".csv", "w", newline="") as f:
        writer = csv.DictWriter(f, fieldnames=keys, restval="")
        writer.writeheader()
        for row in results:
            writer.writerow(row)
    fmt = lambda v: f"{v:.3g}" if isinstance(v, float) else str(v)
    with open(args.out_prefix + ".md", "w") as f:
        f.write("| " + " | ".join(keys) + " |\n|" + "---|" * len(keys) + "\n")
        for row in results:
            f.write("| " + " | ".join(fmt(row.get(k, "")) for k in keys) + " |\n")
    print("wrote " + args.out_prefix + ".csv and .md")


if __name__ == "__main__":
    main()
