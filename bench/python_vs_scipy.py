#!/usr/bin/env python3
"""Benchmark (not a test): formpursuit.simulate called in-process vs SciPy's solve_ivp on the
same matrix, in the same Python process (docs/performance.md section 10).

    export PYTHONPATH=$PWD/build/python
    python3 bench/python_vs_scipy.py [--repeat 5] [--rtol 1e-10] [--atol 1e-10]

The paper scenario, 60 s, outputs every 0.05 s. formpursuit runs CVODE BDF + KLU (the paper's
144 states are above method auto's expm limit of 100); SciPy integrates x' = A x with the very
A, x0 and output times the library exports (simulate(export_system=DIR): A.mtx, x0.txt,
times.txt), with LSODA and BDF at the same rtol/atol and the exact Jacobian A (sparse for BDF).
Each time is the median of --repeat runs; the accuracy column is the relative error against
the exact solution expm(A t) x0 (the export's reference.txt), the contract's
max_k ||x_k - xref_k||_inf / max_k ||xref_k||_inf.
"""

import argparse
import os
import statistics
import tempfile
import time

import numpy as np
import scipy
import scipy.io
import scipy.sparse
from scipy.integrate import solve_ivp

import formpursuit as fp


def median_time(f, repeat):
    times, result = [], None
    for _ in range(repeat):
        start = time.perf_counter()
        result = f()
        times.append(time.perf_counter() - start)
    return statistics.median(times), result


def relative_error(x, ref):
    return float(np.max(np.abs(x - ref)) / np.max(np.abs(ref)))


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=5)
    ap.add_argument("--rtol", type=float, default=1e-10)
    ap.add_argument("--atol", type=float, default=1e-10)
    args = ap.parse_args()
    s = fp.Scenario.paper()
    with tempfile.TemporaryDirectory() as d:
        fp.simulate(s, t_end=0.05, export_system=d, method="bdf")  # A, x0 (the output times: below)
        A = scipy.io.mmread(os.path.join(d, "A.mtx")).tocsr()
        x0 = np.loadtxt(os.path.join(d, "x0.txt"))
        full = fp.simulate(s, export_system=d, method="bdf", rtol=args.rtol, atol=args.atol)
        times = np.loadtxt(os.path.join(d, "times.txt"))
        ref = np.loadtxt(os.path.join(d, "reference.txt"))
    assert np.array_equal(times, full.t)
    n = A.shape[0]
    A_dense = A.toarray()

    def ours():
        return fp.simulate(s, method="bdf", rtol=args.rtol, atol=args.atol, threads=1)

    def scipy_run(method):
        # BDF takes the constant sparse Jacobian; LSODA wants a callable (its `jac or ...`
        # test fails on an array) returning a dense matrix.
        jac = A if method == "BDF" else (lambda t, x: A_dense)
        return solve_ivp(lambda t, x: A @ x, (times[0], times[-1]), x0, method=method, t_eval=times,
                         rtol=args.rtol, atol=args.atol, jac=jac)

    t_ours, run = median_time(ours, args.repeat)
    # The call does the whole pipeline (design, certification, assembly, integration, the rows
    # into NumPy); the integration alone is the summary's integration_seconds.
    t_integration = statistics.median(ours().summary["integration_seconds"] for _ in range(args.repeat))
    rows = [("formpursuit.simulate (whole call)", t_ours, run.summary["stats"]["steps"], None),
            ("  of which CVODE BDF + KLU integration", t_integration, run.summary["stats"]["steps"], None)]
    for method in ("LSODA", "BDF"):
        t, sol = median_time(lambda: scipy_run(method), args.repeat)
        if not sol.success:
            raise SystemExit(f"solve_ivp {method}: {sol.message}")
        rows.append((f"scipy solve_ivp {method}", t, sol.nfev, relative_error(sol.y.T, ref)))
    print(f"paper scenario: {n} states, {len(times)} outputs, rtol {args.rtol:g}, atol {args.atol:g}, "
          f"median of {args.repeat}; numpy {np.__version__}, scipy {scipy.__version__}")
    print(f"formpursuit relative error vs expm(A t) x0: summary verify -> "
          f"{fp.simulate(s, method='bdf', rtol=args.rtol, atol=args.atol, verify=True).summary['verification']['relative_error']:.3g}")
    print(f"{'run':42s} {'wall (s)':>10s} {'ratio':>8s} {'steps/nfev':>11s} {'rel. error':>11s}")
    for name, t, work, err in rows:
        print(f"{name:42s} {t:10.4f} {t / t_ours:8.1f} {work:11d} {'' if err is None else format(err, '.3g'):>11s}")


if __name__ == "__main__":
    main()
