#!/usr/bin/env python3
"""A w / mu sweep with a robustness plot, from the Python package.

    export PYTHONPATH=$PWD/build/python        # after the README's build
    python3 examples/robustness_sweep.py [OUTPUT_DIR]   # default: figures/

1. robust(): each drone's exact robustness set W_i and the abscissa curves of Abar_ci(w).
2. sweep() of every w_i together and of mu_eta: the network abscissa (stable where < 0).
3. montecarlo(): P(stable) for w_i ~ uniform(-2, 5), with its Wilson interval.
Writes OUTPUT_DIR/robustness.png (three panels) and prints the numbers.
"""

import os
import sys

# formpursuit first: it makes Debian's NumPy and matplotlib importable from a pyenv python3 of the
# same version (docs/python.md).
import formpursuit as fp
import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np



def main(out_dir):
    os.makedirs(out_dir, exist_ok=True)
    s = fp.Scenario.paper()

    r = fp.robust(s, w_min=-5, w_max=10)
    for i, intervals in r.intervals.items():
        print(f"W_{i} in [-5, 10]: " + ", ".join(f"[{lo:.6g}, {hi:.6g}] (margin {m:.3g})" for lo, hi, m, _ in intervals))
    w, abscissa = r.curve(601)

    sw = fp.sweep(s, "w", -5, 10, 61)
    mu = fp.sweep(s, "mu_eta", 0.02, 1.0, 50)  # the consensus term -mu_eta delta(L) limits below ~0.33
    report = fp.analyze(s)  # the analyze JSON's keys (docs/report.md)
    print(f"network abscissa {report['network_abscissa']:.6g} 1/s, exact mu_theta threshold "
          f"{report['mu_theta_threshold']:.6g} (sufficient bound {report['mu_theta_bound']:.6g})")

    mc = fp.montecarlo(s, 20000, w_dist="uniform:-2:5", seed=1)
    lo, hi = mc.summary["wilson_interval"]
    print(f"P(stable) for w_i ~ uniform(-2, 5): {mc.p_stable:.4f}, 95 % Wilson [{lo:.4f}, {hi:.4f}]")
    print(f"sweep of every w_i: stable at {sw.stable_points} of {len(sw.values)} values; "
          f"mu_eta: stable at {mu.stable_points} of {len(mu.values)}")

    fig, axes = plt.subplots(3, 1, figsize=(8, 10))
    for j, i in enumerate(s.ids):
        axes[0].plot(w, abscissa[:, j], label=f"Abar_c{i}(w)")
        for lo_i, hi_i, _, _ in r.intervals[i]:
            axes[0].axvspan(lo_i, hi_i, alpha=0.06, color=f"C{j}")
    axes[0].axhline(0, color="k", lw=0.8)
    axes[0].set_xlabel("w")
    axes[0].set_ylabel("abscissa (1/s)")
    axes[0].set_title("robust: per-drone abscissa; shaded: the robustness sets W_i")
    axes[0].legend(fontsize="small")
    axes[1].plot(sw.column("value"), sw.column("network_abscissa"), "o-", ms=3)
    axes[1].axhline(0, color="k", lw=0.8)
    axes[1].set_xlabel("w (every drone)")
    axes[1].set_ylabel("network abscissa (1/s)")
    axes[1].set_title(f"sweep w: stable at {sw.stable_points} of {len(sw.values)} values")
    axes[2].plot(mu.column("value"), mu.column("network_abscissa"), "o-", ms=3)
    axes[2].axhline(0, color="k", lw=0.8)
    axes[2].set_xlabel("mu_eta")
    axes[2].set_ylabel("network abscissa (1/s)")
    axes[2].set_title(f"sweep mu_eta; Monte Carlo w ~ U(-2, 5): P(stable) = {mc.p_stable:.3f}")
    for ax in axes:
        ax.grid(True, alpha=0.3)
    fig.tight_layout()
    path = os.path.join(out_dir, "robustness.png")
    fig.savefig(path, dpi=120)
    plt.close(fig)
    print(path)


if __name__ == "__main__":
    main(sys.argv[1] if len(sys.argv) > 1 else "figures")
