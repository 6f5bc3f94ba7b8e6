#!/usr/bin/env python3
"""SciPy side of studies/benchmarks/compare-peers (run by that script, not by hand).

  peers_scipy.py reference DIR
      Writes DIR/reference.f64 (float64, row k = x(t_k), little-endian, times x n) from
      DIR/reference.txt (formpursuit's dense expm(A t_k) x0) when it exists, otherwise from
      scipy.sparse.linalg.expm_multiply on A.mtx, x0.txt, times.txt; prints its source.
  peers_scipy.py check DIR
      expm_multiply against DIR/reference.txt (a check of the large-system reference).
  peers_scipy.py bdf DIR TOL
      solve_ivp(method='BDF', jac=A as CSR, t_eval=times, rtol=atol=TOL); prints one row
      "scipy|solve_ivp BDF (sparse jac)|TOL|wall s|relative error|note".

Relative error (the contract's): max_k ||x_k - xref_k||_inf / max_k ||xref_k||_inf.
"""
import os
import sys
import time

try:
    import numpy as np
    import scipy
    import scipy.io
    import scipy.sparse
    import scipy.sparse.linalg
    from scipy.integrate import solve_ivp
except ImportError as exc:  # pragma: no cover - exercised on machines without SciPy
    sys.exit(f"error: {exc}; SciPy and NumPy come from 'scripts/bootstrap --bench' "
             "(Debian packages python3-scipy python3-numpy)")


def load(d):
    A = scipy.sparse.csr_matrix(scipy.io.mmread(os.path.join(d, "A.mtx")))
    x0 = np.loadtxt(os.path.join(d, "x0.txt"))
    times = np.loadtxt(os.path.join(d, "times.txt"))
    return A, x0, times


def expm_reference(A, x0, times):
    t_end, k = float(times[-1]), len(times)
    uniform = np.allclose(times, np.linspace(0.0, t_end, k), rtol=0.0, atol=1e-12 * max(1.0, t_end))
    if uniform:
        return scipy.sparse.linalg.expm_multiply(A.tocsc(), x0, start=0.0, stop=t_end, num=k, endpoint=True)
    rows, x, t = [x0], x0, float(times[0])
    for tk in times[1:]:
        x = scipy.sparse.linalg.expm_multiply(A.tocsc() * (tk - t), x)
        rows.append(x)
        t = tk
    return np.array(rows)


def relative_error(X, R):
    return float(np.max(np.max(np.abs(X - R), axis=1)) / np.max(np.max(np.abs(R), axis=1)))


def cmd_reference(d):
    A, x0, times = load(d)
    txt = os.path.join(d, "reference.txt")
    start = time.perf_counter()
    if os.path.exists(txt):
        R = np.loadtxt(txt, ndmin=2)
        source = "formpursuit dense expm(A dt) propagation (reference.txt)"
    else:
        R = expm_reference(A, x0, times)
        source = "scipy.sparse.linalg.expm_multiply (no reference.txt: more than 3000 states)"
    assert R.shape == (len(times), A.shape[0]), R.shape
    np.ascontiguousarray(R, dtype="<f8").tofile(os.path.join(d, "reference.f64"))
    print(f"reference: {source}, {R.shape[0]} times x {R.shape[1]} states, "
          f"{time.perf_counter() - start:.3g} s, max ||xref||_inf {np.max(np.abs(R)):.6g}")


def cmd_check(d):
    A, x0, times = load(d)
    R = np.loadtxt(os.path.join(d, "reference.txt"), ndmin=2)
    start = time.perf_counter()
    E = expm_reference(A, x0, times)
    print(f"reference check: expm_multiply vs formpursuit's dense expm on {A.shape[0]} states: "
          f"relative difference {relative_error(E, R):.3g} ({time.perf_counter() - start:.3g} s)")


def cmd_bdf(d, tol):
    A, x0, times = load(d)
    R = np.fromfile(os.path.join(d, "reference.f64"), dtype="<f8").reshape(len(times), A.shape[0])
    fun = lambda t, x: A @ x  # noqa: E731
    start = time.perf_counter()
    sol = solve_ivp(fun, (float(times[0]), float(times[-1])), x0, method="BDF", t_eval=times,
                    jac=A, rtol=tol, atol=tol)
    wall = time.perf_counter() - start
    if not sol.success or sol.y.shape[1] != len(times):
        print(f"scipy|solve_ivp BDF (sparse jac)|{tol:g}|{wall:.3g}|failed|{sol.message}")
        return
    err = relative_error(sol.y.T, R)
    print(f"scipy|solve_ivp BDF (sparse jac)|{tol:g}|{wall:.3g}|{err:.3g}|"
          f"nfev {sol.nfev}, njev {sol.njev}, nlu {sol.nlu}; SciPy {scipy.__version__}")


def main(argv):
    if len(argv) >= 3 and argv[1] == "reference":
        cmd_reference(argv[2])
    elif len(argv) >= 3 and argv[1] == "check":
        cmd_check(argv[2])
    elif len(argv) >= 4 and argv[1] == "bdf":
        cmd_bdf(argv[2], float(argv[3]))
    else:
        sys.exit(__doc__)


if __name__ == "__main__":
    main(sys.argv)
