#!/usr/bin/env python3
"""The paper's Figs. 3-5 (Gao et al., Drones 2024, 8, 455, Section 4) from the Python package.

    export PYTHONPATH=$PWD/build/python        # after the README's build
    python3 examples/paper_figures.py [OUTPUT_DIR]   # default: figures/

Writes into OUTPUT_DIR (made if missing):
    fig3-control-inputs.png     u_i per axis vs t (w_i = 0.5), peak |u| in the title
    fig4-trajectories.png       3-D trajectories, the formation at t = 20, 40, 60 s
    fig5a-tracking-errors-w0.png   e_i per axis and max-norm (log), w_i = 0
    fig5b-tracking-errors.png      the same with the paper's w_i = 0.5
"""

import os
import sys

# formpursuit first: it makes Debian's NumPy and matplotlib importable from a pyenv python3 of the
# same version (docs/python.md).
import formpursuit as fp
import matplotlib

matplotlib.use("Agg")  # files only: no display needed
import matplotlib.pyplot as plt
import numpy as np


AXES = "xyz"


def fig3(run, path):
    fig, axes = plt.subplots(3, 1, sharex=True, figsize=(8, 7))
    for a, ax in enumerate(axes):
        for j, i in enumerate(run.ids):
            ax.plot(run.t, run.u[:, j, a], label=f"drone {i}")
        ax.set_ylabel(f"u_{AXES[a]} (m/s$^2$)")
        ax.grid(True, alpha=0.3)
    axes[0].legend(ncol=4, fontsize="small")
    axes[-1].set_xlabel("t (s)")
    fig.suptitle(f"Fig. 3: control inputs (peak |u| = {run.summary['peak_u']:.6g} m/s$^2$)")
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def fig4(run, path):
    fig = plt.figure(figsize=(8, 7))
    ax = fig.add_subplot(projection="3d")
    for j, i in enumerate(run.ids):
        ax.plot(run.p[:, j, 0], run.p[:, j, 1], run.p[:, j, 2], label=f"drone {i}")
        ax.scatter(*run.p[0, j], marker="o")
    ax.plot(run.r0[:, 0], run.r0[:, 1], run.r0[:, 2], "k--", label="target")
    ax.scatter(*run.r0[0], marker="*", s=120, color="k")
    for t_mark in (20.0, 40.0, 60.0):
        k = int(np.argmin(np.abs(run.t - t_mark)))
        ring = np.vstack([run.p[k], run.p[k, :1]])  # drones joined 1-2-3-4-1
        ax.plot(ring[:, 0], ring[:, 1], ring[:, 2], color="gray", lw=0.8)
        for j in range(len(run.ids)):
            ax.plot(*zip(run.p[k, j], run.r0[k]), color="gray", lw=0.5, ls=":")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.set_zlabel("z (m)")
    ax.legend(fontsize="small")
    ax.set_title("Fig. 4: trajectories and the formation at t = 20, 40, 60 s")
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def fig5(run, title, path):
    fig, axes = plt.subplots(4, 1, sharex=True, figsize=(8, 9))
    for a in range(3):
        for j, i in enumerate(run.ids):
            axes[a].plot(run.t, run.e[:, j, a], label=f"drone {i}")
        axes[a].set_ylabel(f"e_{AXES[a]} (m)")
        axes[a].grid(True, alpha=0.3)
    norms = np.abs(run.e).max(axis=2)  # ||e_i||_inf, shape (n, N)
    for j, i in enumerate(run.ids):
        axes[3].semilogy(run.t, np.maximum(norms[:, j], 1e-16), label=f"drone {i}")
    axes[3].set_ylabel("||e_i||_inf (m)")
    axes[3].grid(True, which="both", alpha=0.3)
    axes[0].legend(ncol=4, fontsize="small")
    axes[-1].set_xlabel("t (s)")
    s = run.summary
    fig.suptitle(f"{title}: max|e| final {s['final_error']:.3g} m, settling {s['settling_time']:.4g} s")
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def main(out_dir):
    os.makedirs(out_dir, exist_ok=True)
    paper = fp.Scenario.paper()  # w_i = 0.5 for every drone
    run = fp.simulate(paper)
    nominal = fp.simulate(paper.copy().set_w({i: 0.0 for i in paper.ids}))
    written = [os.path.join(out_dir, name) for name in (
        "fig3-control-inputs.png", "fig4-trajectories.png",
        "fig5a-tracking-errors-w0.png", "fig5b-tracking-errors.png")]
    fig3(run, written[0])
    fig4(run, written[1])
    fig5(nominal, "Fig. 5(a): tracking errors, w_i = 0", written[2])
    fig5(run, "Fig. 5(b): tracking errors, w_i = 0.5", written[3])
    for path in written:
        print(path)


if __name__ == "__main__":
    main(sys.argv[1] if len(sys.argv) > 1 else "figures")
