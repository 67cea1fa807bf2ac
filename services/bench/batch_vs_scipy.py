#!/usr/bin/python3
"""Ceres batch smoother vs scipy.optimize.least_squares on the same data.

usage: /usr/bin/python3 services/bench/batch_vs_scipy.py [--bin build/bin] [--measurements N]...

For each N: `meshsense-lab batch-data` writes the data set of BM_BatchSmoother/N (and the Ceres
solution), scipy solves the same problem from the same start (residuals (h - z)/sigma plus the
square-root-information prior of P0, analytic Jacobian, default tolerances 1e-8) with 'lm' and
'trf', timed as the median of repeated solves; `meshsense-bench` times BM_BatchSmoother/N and
BM_BatchSmootherDenseBlock/N (median of repetitions; covariance included for Ceres, not for scipy).
Wall and CPU times are both reported: on a shared machine the CPU-time ratio is the stable one. Prints one JSON object:
times, ratios scipy / Ceres, and how far apart the solutions are.
"""
import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time

import numpy as np
from scipy.optimize import least_squares

LN10 = np.log(10.0)


def problem(csv, info):
    d = np.loadtxt(csv, delimiter=",", skiprows=1)
    sx, sy, sz, z = d[:, 3], d[:, 4], d[:, 5], d[:, 6]
    w = 1.0 / np.sqrt(info["r_db2"])
    x0 = np.array(info["start"], dtype=float)
    s = 1.0 / np.sqrt(np.array(info["prior_diag"], dtype=float))  # diagonal P0: L^-1 = diag
    sz2 = sz * sz
    n = len(z)

    def fun(x):
        r2 = np.maximum(1.0, (x[0] - sx) ** 2 + (x[1] - sy) ** 2 + sz2)
        e = (x[2] - 5.0 / LN10 * x[3] * np.log(r2) - z) * w
        return np.concatenate([e, s * (x - x0)])

    def jac(x):
        dx, dy = x[0] - sx, x[1] - sy
        r2 = np.maximum(1.0, dx * dx + dy * dy + sz2)
        k = -10.0 / LN10 * x[3] / r2 * w
        j = np.empty((n + 4, 4))
        j[:n, 0] = k * dx
        j[:n, 1] = k * dy
        j[:n, 2] = w
        j[:n, 3] = -5.0 / LN10 * np.log(r2) * w
        j[n:, :] = np.diag(s)
        return j

    return fun, jac, x0


def time_solve(fun, jac, x0, method, min_time=1.0):
    """Median wall and CPU (process) time of one solve."""
    times, cpu, res = [], [], None
    t_end = time.perf_counter() + min_time
    while time.perf_counter() < t_end or len(times) < 5:
        t0, c0 = time.perf_counter(), time.process_time()
        res = least_squares(fun, x0, jac=jac, method=method)
        times.append(time.perf_counter() - t0)
        cpu.append(time.process_time() - c0)
    return statistics.median(times), statistics.median(cpu), res


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--bin", default=os.path.join(os.getcwd(), "build", "bin"))
    ap.add_argument("--measurements", type=int, nargs="+", default=[1000, 10000])
    ap.add_argument("--repetitions", type=int, default=5)
    a = ap.parse_args()
    out = {"scipy": __import__("scipy").__version__, "numpy": np.__version__, "runs": []}
    with tempfile.TemporaryDirectory() as tmp:
        for n in a.measurements:
            csv = os.path.join(tmp, f"batch{n}.csv")
            info = json.loads(subprocess.run(
                [os.path.join(a.bin, "meshsense-lab"), "batch-data", "--measurements", str(n),
                 "--out", csv, "--json"], check=True, capture_output=True, text=True).stdout)
            fun, jac, x0 = problem(csv, info)
            row = {"measurements": n}
            for method in ("lm", "trf"):
                t, c, res = time_solve(fun, jac, x0, method)
                row[f"scipy_{method}_ms"] = t * 1e3
                row[f"scipy_{method}_cpu_ms"] = c * 1e3
                row[f"scipy_{method}_nfev"] = int(res.nfev)
                row[f"scipy_{method}_cost"] = float(res.cost)
                row[f"scipy_{method}_x"] = res.x.tolist()
            bench = json.loads(subprocess.run(
                [os.path.join(a.bin, "meshsense-bench"),
                 f"--benchmark_filter=^BM_BatchSmoother(DenseBlock)?/{n}$",
                 "--benchmark_format=json", f"--benchmark_repetitions={a.repetitions}",
                 "--benchmark_report_aggregates_only=true"],
                check=True, capture_output=True, text=True).stdout)
            for b in bench["benchmarks"]:
                if b.get("aggregate_name") != "median":
                    continue
                scale = {"ns": 1e-6, "us": 1e-3, "ms": 1.0, "s": 1e3}[b["time_unit"]]
                key = "ceres" if b["run_name"].startswith("BM_BatchSmoother/") else "ceres_dense"
                row[f"{key}_ms"] = b["real_time"] * scale
                row[f"{key}_cpu_ms"] = b["cpu_time"] * scale
            row["ceres_iterations"] = info["ceres"]["iterations"]
            row["ceres_cost"] = info["ceres"]["final_cost"]
            row["ceres_x"] = info["ceres"]["x"]
            row["ratio_lm_over_ceres"] = row["scipy_lm_ms"] / row["ceres_ms"]
            row["ratio_trf_over_ceres"] = row["scipy_trf_ms"] / row["ceres_ms"]
            row["ratio_lm_over_ceres_cpu"] = row["scipy_lm_cpu_ms"] / row["ceres_cpu_ms"]
            row["ratio_lm_over_ceres_dense_cpu"] = row["scipy_lm_cpu_ms"] / row["ceres_dense_cpu_ms"]
            row["max_abs_dx_lm_m"] = float(np.max(np.abs(
                np.array(row["scipy_lm_x"][:2]) - np.array(row["ceres_x"][:2]))))
            out["runs"].append(row)
            print(f"n={n}: wall ms: ceres {row['ceres_ms']:.3f} (dense block "
                  f"{row['ceres_dense_ms']:.3f}), scipy lm {row['scipy_lm_ms']:.3f}, trf "
                  f"{row['scipy_trf_ms']:.3f}; cpu ms: ceres {row['ceres_cpu_ms']:.3f} (dense "
                  f"{row['ceres_dense_cpu_ms']:.3f}), lm {row['scipy_lm_cpu_ms']:.3f}, trf "
                  f"{row['scipy_trf_cpu_ms']:.3f}; lm/ceres wall {row['ratio_lm_over_ceres']:.2f} "
                  f"cpu {row['ratio_lm_over_ceres_cpu']:.2f}", file=sys.stderr)
    print(json.dumps(out, indent=1))


if __name__ == "__main__":
    main()
