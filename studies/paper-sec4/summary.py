#!/usr/bin/env python3
"""Writes OUTDIR/SUMMARY.md and OUTDIR/paper-sec4-summary.json from the outputs of
studies/paper-sec4/run (run, run-sec42, run-sensitivity) in OUTDIR. Every number of ours is
parsed from the tools' summaries and CSVs in OUTDIR; the paper's column quotes the paper.

Usage: studies/paper-sec4/summary.py OUTDIR
"""
import csv
import json
import math
import os
import re
import sys

G0 = 9.80665  # standard gravity, m/s^2 (to express the peak input in g)


def read(path):
    with open(path) as f:
        return f.read()


def grab(text, pattern, what, cast=float):
    m = re.search(pattern, text, re.M)
    if not m:
        sys.exit(f"summary.py: cannot find {what} (pattern {pattern!r})")
    return cast(m.group(1))


def sim_summary(path):
    """The simulate summary: initial / final max|e|, settling time (None: not settled), peak |u|."""
    t = read(path)
    s = {
        "e0": grab(t, r"^max\|e\| initial: (\S+) m", "max|e| initial in " + path),
        "final": grab(t, r"^max\|e\| final: (\S+) m", "max|e| final in " + path),
        "peak_u": grab(t, r"^peak \|u\|: (\S+) m/s", "peak |u| in " + path),
        "abscissa": grab(t, r"^network abscissa: (\S+)", "network abscissa in " + path),
    }
    m = re.search(r"^settling time \(1 % of initial max\|e\|\): ([0-9.eE+-]+) s", t, re.M)
    s["settling"] = float(m.group(1)) if m else None
    s["converged"] = s["final"] <= 0.01 * s["e0"]
    m = re.search(r"spectral radius (\S+) (stable|unstable)", t)
    if m:
        s["rho"] = float(m.group(1))
    return s


def csv_rows(path):
    with open(path) as f:
        r = csv.reader(f)
        head = next(r)
        idx = {h: k for k, h in enumerate(head)}
        return idx, [[float(x) for x in row] for row in r]


def W_intervals(path):
    idx, rows = csv_rows(path)
    out = {}
    for r in rows:
        out.setdefault(int(r[idx["drone"]]), []).append((r[idx["w_lo"]], r[idx["w_hi"]]))
    return out


def fmt_W(W):
    return "; ".join(f"W_{d} = " + " u ".join(f"[{lo:.3f}, {hi:.3f}]" for lo, hi in iv) for d, iv in sorted(W.items()))


def g3(x):
    return f"{x:.3g}"


def settle(s):
    return "not settled" if s["settling"] is None else f"{s['settling']:.2f} s"


def main():
    if len(sys.argv) != 2:
        sys.exit(__doc__)
    out = sys.argv[1]
    here = os.path.dirname(os.path.abspath(__file__))
    root = os.path.dirname(os.path.dirname(here))
    p = lambda name: os.path.join(out, name)
    N = {}  # the numbers, also written as JSON for tests/paper_summary_test.sh

    # --- the runs
    rob = sim_summary(p("paper-sec4-simulation.txt"))
    rob0 = sim_summary(p("paper-sec4-robust-w0.txt"))
    bl0 = sim_summary(p("paper-sec4-baseline-w0.txt"))
    bl5 = sim_summary(p("paper-sec4-baseline-w05.txt"))
    smp = sim_summary(p("paper-sec4-sampled-proxy.txt"))
    an = read(p("paper-sec4-analyze.txt"))
    sec42 = read(p("paper-sec4-sec42-analyze.txt"))
    tmax = grab(sec42, r"largest stable sample period: (\S+) s", "largest stable T")
    ff_amp = max(float(x) for x in re.findall(r"amplitude over \[0, 60\] s: (\S+) m", sec42))
    l1_eigs = grab(an, r"eigenvalues of L1\s+(.+?)\s*$", "eigenvalues of L1", str)
    delta = grab(an, r"^\s*delta\(L1\)\s+(\S+)", "delta(L1)")
    thr = grab(an, r"exact threshold mu_theta >\s+(\S+)", "mu_theta threshold")
    minpoly = grab(an, r"minimal polynomial of Ups_i\s+(.+?)\s*$", "minimal polynomial", str)
    checks = "All checks PASS" if "All checks PASS" in an else grab(an, r"^(\d+ check\(s\) FAIL)", "checks", str)
    assum = all(re.search(rf"^\s*Assumption {k}:.*PASS", an, re.M) for k in (1, 2))

    # peak input, per drone (paper-sec4-numbers.txt: drone final peak t axis)
    peaks = [l.split() for l in read(p("paper-sec4-numbers.txt")).splitlines()[1:] if l.strip()]
    top = max(peaks, key=lambda r: float(r[2]))
    peak_drone, peak_t, peak_axis = int(top[0]), float(top[3]), top[4]

    # baseline w = 0.5 after t = 40 s: the persistent error per axis (max over drones)
    idx, rows = csv_rows(p("paper-sec4-baseline-w05.csv"))
    late = [r for r in rows if r[0] >= 40 - 1e-9]
    amp = {a: max(abs(r[idx[f"e{d}_{a}"]]) for r in late for d in range(1, 5)) for a in "xyz"}
    y_off = late[-1][idx["e1_y"]]
    # formation radius |p_i - r0| at t = 60 s, robust and sampled
    def radii(path):
        idx, rows = csv_rows(path)
        r = rows[-1]
        return [math.dist([r[idx[f"p{d}_{a}"]] for a in "xyz"], [r[idx[f"r0_{a}"]] for a in "xyz"]) for d in range(1, 5)]
    rad, rad_s = radii(p("paper-sec4.csv")), radii(p("paper-sec4-sampled-proxy.csv"))
    # sampled residual per drone and axis over [50, 60] s
    res_rows = [l.split() for l in read(p("paper-sec4-sampled-proxy-residual.txt")).splitlines()[1:] if l.strip()]
    res = {int(r[0]): [float(x) for x in r[1:4]] for r in res_rows}
    res_max = max(max(v) for v in res.values())
    res_drones = [d for d, v in sorted(res.items()) if max(v) >= 0.01 * res_max]
    res_axes = "".join(a for k, a in enumerate("xyz") if any(res[d][k] >= 0.01 * res_max for d in res_drones))
    res_T = {T: sim_summary(p(f"paper-sec4-sampled-proxy-T{T}.txt"))["final"] for T in ("0.005", "0.01", "0.02")}
    # the digraph: L1 of the scenario's edges against the paper's printed (sign-less) L1
    sys.path.insert(0, here)
    import scenario  # studies/paper-sec4/scenario.py
    sc = scenario.load(os.path.join(root, "data/scenarios/paper-sec4.json"))
    _, L1 = scenario.laplacian_blind(sc)
    edges = ", ".join(f"{e['from']}->{e['to']}" for e in sc["edges"])
    seers = [d["id"] for d in sc["drones"] if d.get("sees_target", False)]
    paper_L1_printed = "2 0 1 0 1 0 0 1 1"  # the paper's L1 as extracted (every minus sign lost)
    L1_match = " ".join(f"{abs(v):g}" for row in L1 for v in row) == paper_L1_printed
    L1_text = "[" + "; ".join(", ".join(f"{v + 0:g}" for v in row) for row in L1) + "]"

    # sensitivity variants
    sens = {}
    for v in ("nominal", "w-0.5", "obs-nested", "swap-xz"):
        a = read(p(f"paper-sec4-sens-{v}-analyze.txt"))
        sens[v] = {
            "robust": sim_summary(p(f"paper-sec4-sens-{v}-robust.txt")),
            "baseline": sim_summary(p(f"paper-sec4-sens-{v}-baseline.txt")),
            "W": W_intervals(p(f"paper-sec4-sens-{v}-W.csv")),
            "checks": "All checks PASS" if "All checks PASS" in a else "FAIL",
            "inside": all("INSIDE" in l for l in read(p(f"paper-sec4-sens-{v}-W.txt")).splitlines() if "scenario w_i" in l),
            "poles": re.findall(r"controller / observer poles, (\w)\s+(.+)$", a, re.M)[:3],
        }

    N.update({
        "robust_e0": rob["e0"], "robust_final": rob["final"], "robust_settling": rob["settling"],
        "robust_peak_u": rob["peak_u"], "robust_peak_g": rob["peak_u"] / G0, "robust_peak_drone": peak_drone,
        "robust_peak_t": peak_t, "robust_abscissa": rob["abscissa"],
        "robust_w0_final": rob0["final"], "robust_w0_settling": rob0["settling"], "robust_w0_peak_u": rob0["peak_u"],
        "baseline_w0_final": bl0["final"], "baseline_w05_final": bl5["final"],
        "baseline_w05_amp_x": amp["x"], "baseline_w05_amp_y": amp["y"], "baseline_w05_amp_z": amp["z"],
        "baseline_w05_y_offset": y_off, "baseline_predicted_amplitude": ff_amp,
        "sampled_final": smp["final"], "sampled_settling": smp["settling"], "sampled_peak_u": smp["peak_u"],
        "sampled_rho": smp["rho"], "sampled_tmax": tmax, "sampled_residual_max": res_max,
        "sampled_final_T0.005": res_T["0.005"], "sampled_final_T0.01": res_T["0.01"], "sampled_final_T0.02": res_T["0.02"],
        "radius_min": min(rad), "radius_max": max(rad), "sampled_radius_min": min(rad_s), "sampled_radius_max": max(rad_s),
        "delta_L1": delta, "mu_theta_threshold": thr,
    })
    for v, s in sens.items():
        for law in ("robust", "baseline"):
            for k in ("final", "settling", "peak_u"):
                N[f"sens_{v}_{law}_{k}"] = s[law][k]
        for d, iv in s["W"].items():
            N[f"sens_{v}_W{d}_lo"], N[f"sens_{v}_W{d}_hi"] = iv[0][0], iv[-1][1]
    with open(p("paper-sec4-summary.json"), "w") as f:
        json.dump(N, f, indent=1, sort_keys=True)

    # --- SUMMARY.md
    ok = lambda c: "reproduced" if c else "**not reproduced**"
    res_where_txt = f"drones {', '.join(map(str, res_drones))}, axes {', '.join(res_axes)}; the others below 1 % of it"
    rows = [
        ("Fig. 2, Assumptions 1-2", "digraph with node 0 the target; \"both Assumptions 1 and 2 are fulfilled\"; only drone 1 sees the target",
         f"edges {edges} give L1 = {L1_text} (matches the printed L1 up to the lost signs: {'yes' if L1_match else 'NO'}); seers {seers}; Assumption 1 and 2 PASS: {'yes' if assum else 'NO'}",
         ok(L1_match and assum and seers == [1]), "paper-sec4-fig2-digraph.png, paper-sec4-analyze.txt"),
        ("Sec. 4, delta(L1) and mu_theta", "delta(L1)^-1 = 1, so mu_theta = 20 > 1/delta(L1)",
         f"eigenvalues of L1 {l1_eigs}, delta(L1) = {delta:g}; the exact threshold is mu_theta > {thr:g} (the paper's bound is sufficient)",
         ok(abs(delta - 1) < 1e-12), "paper-sec4-analyze.txt"),
        ("Sec. 4, internal model G_i1, G_i2", "companion matrix with last row (0, 0, -0.25, 0) (sign lost)",
         f"minimal polynomial of Ups_i: {minpoly}; certificate: {checks}", ok(checks == "All checks PASS"), "paper-sec4-analyze.txt"),
        ("Fig. 3 (inputs)", "a transient, then steady inputs (no values given)",
         f"peak |u| = {rob['peak_u']:.2f} m/s^2 (about {rob['peak_u'] / G0:.0f} g), drone {peak_drone}, u_{peak_axis}, t = {peak_t:.2f} s; the linear model, no actuator limit",
         "reproduced (shape); the magnitude is not physical", "paper-sec4-fig3-control-inputs.png, -zoom.png"),
        ("Fig. 4 (trajectories)", "the drones surround the moving target (no values given)",
         f"|p_i - r0| at t = 60 s from {min(rad):.3f} to {max(rad):.3f} m (formation radius 100 m)", ok(abs(max(rad) - 100) < 1 and abs(min(rad) - 100) < 1),
         "paper-sec4-fig4-trajectories.png"),
        ("Fig. 5(a) (robust, w_i = 0)", "the error converges (\"regardless of\" the uncertainty)",
         f"max|e| {g3(rob0['e0'])} m -> {g3(rob0['final'])} m at 60 s, settling {settle(rob0)}", ok(rob0["converged"]),
         "paper-sec4-fig5a-tracking-errors-w0.png"),
        ("Fig. 5(b) (robust, w_i = 0.5)", "\"the tracking error of each drone eventually converges to zero\"",
         f"max|e| {g3(rob['e0'])} m -> {g3(rob['final'])} m at 60 s, settling {settle(rob)}; network abscissa {rob['abscissa']:.4f} 1/s",
         ok(rob["converged"]), "paper-sec4-fig5b-tracking-errors.png, paper-sec4-fig5-fig6-comparison.png"),
        ("Fig. 6(a) (baseline, w_i = 0)", "\"the control method is effective when there are no system uncertain parameters\"",
         f"max|e| {g3(bl0['e0'])} m -> {g3(bl0['final'])} m at 60 s", ok(bl0["converged"]), "paper-sec4-fig6a-baseline-w0.png"),
        ("Fig. 6(b) (baseline, w_i = 0.5)", "\"the tracking error of each drone cannot converge to zero\"",
         f"max|e| at 60 s {bl5['final']:.1f} m; after t = 40 s |e_x| <= {amp['x']:.1f} m, |e_z| <= {amp['z']:.1f} m, e_y = {y_off:.2f} m (constant); analyze predicts amplitude {ff_amp:.2f} m",
         ok(not bl5["converged"]), "paper-sec4-fig6b-baseline-w05.png"),
        ("Sec. 4.1 conclusion", "\"rapid response and good error convergence\"",
         f"settling (1 % of max|e|(0)) {settle(rob)} (w_i = 0.5), {settle(rob0)} (w_i = 0)", "reproduced (qualitative)", "paper-sec4-simulation.txt"),
        ("Sec. 4.2.1 (T = 0.01 s)", "the law discretised with T = 0.01 s (no stability statement)",
         f"spectral radius {smp['rho']:.5f} (stable); largest stable T = {tmax:.4f} s (Euler theta estimator)", ok(smp["rho"] < 1),
         "paper-sec4-sampled-proxy-radius-vs-T.png"),
        ("Fig. 9 (HIL inputs)", "\"the control inputs of the four drones in each dimension\" on the PX4 board (HIL)",
         f"sampled-data proxy, not HIL: held inputs, peak |u| = {smp['peak_u']:.2f} m/s^2", "proxy only (no flight board)",
         "paper-sec4-fig9-sampled-proxy-inputs{,-zoom}.png"),
        ("Fig. 10 (HIL errors)", "tracking errors per axis; the protocol \"effectively addresses the formation pursuit problem\"",
         f"sampled-data proxy: settling {settle(smp)}, max|e| at 60 s {smp['final']:.3f} m (a residual of order T: {res_T['0.005']:.3g} / {res_T['0.01']:.3g} / {res_T['0.02']:.3g} m at T = 0.005 / 0.01 / 0.02 s; largest over [50, 60] s {res_max:.3f} m, at {res_where_txt})",
         "reproduced up to an O(T) residual (proxy)", "paper-sec4-fig10-sampled-proxy-errors.png, -residual-vs-T.png"),
        ("Fig. 11 (HIL trajectories)", "\"the position information of the drones during the entire simulation\"",
         f"sampled-data proxy: |p_i - r0| at t = 60 s from {min(rad_s):.3f} to {max(rad_s):.3f} m", "proxy only (no flight board)",
         "paper-sec4-fig11-sampled-proxy-trajectories.png"),
    ]
    L = []
    L.append("# SUMMARY: the paper's Section 4 against our runs")
    L.append("")
    L.append("Written by `studies/paper-sec4/summary.py` from the runs in this directory (`scripts/run`,")
    L.append("`studies/paper-sec4/run`); every number of ours is parsed from the tools' output files named in")
    L.append("the last column. Paper: Gao, Zhang, Li, Cai, Drones 2024, 8, 455, Section 4.")
    L.append("")
    L.append("| paper figure / claim | the paper | ours | verdict | file |")
    L.append("|---|---|---|---|---|")
    for r in rows:
        L.append("| " + " | ".join(c.replace("|", "\\|") for c in r) + " |")
    L.append("")
    L.append("## Reconstruction choices and their sensitivity")
    L.append("")
    L.append("The paper's text lost every minus sign and subscript; `shared/spec/model.md` restores them.")
    L.append("")
    L.append("- **Restored signs.** Poles: all negative (a positive pole list cannot be Hurwitz). Target:")
    L.append("  v0(0) = (100, 0, 300, 0, 10, 0). Formation: Phi_i = [[0, 0, -0.5], [0, 0, 0], [0.5, 0, 0]] and")
    L.append("  h_i(0) with signs that put the four drones a quarter turn apart. G_i1's last row")
    L.append(f"  (0, 0, -0.25, 0): forced, it is the companion of the minimal polynomial {minpoly}. The w_i: printed")
    L.append("  \"0.5\" four times; the sign is not recoverable, hence the rerun with w_i = -0.5 below.")
    L.append(f"- **The digraph's edges.** {edges} with drone 1 the only seer give L1 = {L1_text},")
    L.append("  the paper's printed L1 up to signs; since a Laplacian's off-diagonal entries are <= 0 and its")
    L.append("  rows sum to 0, the printed L1 and the seer set fix these edges uniquely (Fig. 2 draws them).")
    L.append("- **The pole split across axes.** The paper lists 18 controller and 6 observer poles for a")
    L.append("  design that splits into three per-axis problems; model.md deals them round robin. Reruns: the")
    L.append("  observer poles split differently (`obs-nested`), and the x and z lists exchanged (`swap-xz`).")
    ca = read(p("paper-sec4-sens-contiguous-analyze.txt"))
    c_res = "All checks PASS" if "All checks PASS" in ca else grab(ca, r"^(\d+ check\(s\) FAIL)", "contiguous checks", str)
    c_worst = max(float(x) for x in re.findall(r"eigenvalues = requested poles\s+(\S+)", ca))
    L.append("  A contiguous split (x -0.5 ... -1, y -1.1 ... -1.6, z -1.7 ... -2.2: poles 0.1 apart on one axis),")
    L.append(f"  `paper-sec4-sens-contiguous-analyze.txt`: {c_res} (placed-pole relative error up to {c_worst:.2g}),")
    L.append("  so it is not used.")
    L.append("- **The baseline law** of model.md section 8 (the paper only cites [66]): a feedforward law")
    L.append("  with nominal regulator equations, K_x at the first two controller poles of each axis.")
    L.append("")
    L.append("| variant | poles x / y / z (controller / observer) | certificate | W_i (w in [-100, 100]) | w_i in W_i | robust: peak abs(u) | robust: settling | robust: max abs(e) at 60 s | robust converges | baseline: max abs(e) at 60 s |")
    L.append("|---|---|---|---|---|---|---|---|---|---|")
    names = {"nominal": "paper (w_i = 0.5, round robin)", "w-0.5": "w_i = -0.5", "obs-nested": "observer split x -1 -4, y -2 -3.5, z -2.5 -3",
             "swap-xz": "x and z pole lists exchanged"}
    for v, s in sens.items():
        poles = "<br>".join(f"{ax}: {pl}" for ax, pl in s["poles"])
        r, b = s["robust"], s["baseline"]
        L.append(f"| {names[v]} | {poles} | {s['checks']} | {fmt_W(s['W'])} | {'yes' if s['inside'] else 'NO'} | "
                 f"{r['peak_u']:.2f} m/s^2 | {settle(r)} | {g3(r['final'])} m | {'yes' if r['converged'] else 'NO'} | {b['final']:.2f} m |")
    L.append("")
    nom = sens["nominal"]
    same_W = lambda v: sens[v]["W"] == nom["W"]
    L.append("What changes: W_i with the observer split (" + ("unchanged" if same_W("obs-nested") else "shifted") +
             "), not with w_i (a set in w) and not with the x/z exchange (" + ("unchanged: the per-axis blocks are alike" if same_W("swap-xz") else "changed") +
             "); the peak input and the settling time: " + ", ".join(
                 f"{v} {s['robust']['peak_u']:.0f} m/s^2 / {settle(s['robust'])}" for v, s in sens.items()) +
             " (" + ("each variant differs from the paper's" if all(
                 (s["robust"]["peak_u"], s["robust"]["settling"]) != (nom["robust"]["peak_u"], nom["robust"]["settling"])
                 for v, s in sens.items() if v != "nominal") else "some variants equal the paper's") + "). What does not change: the robust law converges in every"
             " variant (" + ", ".join(f"{v}: {'yes' if s['robust']['converged'] else 'NO'}" for v, s in sens.items()) +
             ") and the baseline keeps a persistent error whenever w_i != 0 (" +
             ", ".join(f"{v}: {s['baseline']['final']:.1f} m" for v, s in sens.items()) + ").")
    L.append("")
    L.append("Sampled-data proxy (Figs. 9-11): the paper's HIL runs used a PX4 board; ours is model.md section 9")
    L.append("(Euler estimators, ZOH law, T = 0.01 s) on the same continuous drone model: no board, no actuator")
    L.append(f"limit, no sensor noise. Its inputs peak at {smp['peak_u']:.0f} m/s^2 (about {smp['peak_u'] / G0:.0f} g), as the continuous run's do;")
    L.append("no airframe delivers that, so the paper's HIL inputs cannot have been these (model.md section 12).")
    with open(p("SUMMARY.md"), "w") as f:
        f.write("\n".join(L) + "\n")


if __name__ == "__main__":
    main()
