#!/usr/bin/env python3
"""Checks results/SUMMARY.md and the numbers quoted in the docs against the runs.

Usage: tests/paper_summary_check.py OUTDIR SOURCE_DIR

OUTDIR holds a fresh `studies/paper-sec4/run --no-figures OUTDIR` (see paper_summary_test.sh).
The values are derived here again from the tools' own outputs (the simulate/analyze summaries
and the trajectory CSVs), independently of studies/paper-sec4/summary.py, and then
  1. SUMMARY.md must have a row for every figure and numbered claim of Section 4, five cells
     each, and every row's "ours" cell must print the values derived here;
  2. every number that README.md, studies/paper-sec4/README.md and docs/sampled-data.md /
     docs/simulation.md quote about these runs must agree with the run at its printed precision.
Prints one line per failed check and exits 1 if any failed.
"""
import csv
import os
import re
import sys

failures = []


def fail(msg):
    failures.append(msg)
    print("FAIL: " + msg)


def read(path):
    with open(path) as f:
        return f.read()


def num(text, pattern, what):
    m = re.search(pattern, text, re.M)
    if not m:
        fail(f"cannot parse {what}")
        return float("nan")
    return float(m.group(1))


def sim(path):
    t = read(path)
    m = re.search(r"^settling time \(1 % of initial max\|e\|\): ([0-9.]+) s", t, re.M)
    return {
        "e0": num(t, r"^max\|e\| initial: (\S+) m", path + " initial"),
        "final": num(t, r"^max\|e\| final: (\S+) m", path + " final"),
        "peak_u": num(t, r"^peak \|u\|: (\S+) m/s", path + " peak u"),
        "abscissa": num(t, r"^network abscissa: (\S+)", path + " abscissa"),
        "settling": float(m.group(1)) if m else None,
        "text": t,
    }


def columns(path):
    with open(path) as f:
        r = csv.reader(f)
        head = next(r)
        return {h: k for k, h in enumerate(head)}, [[float(x) for x in row] for row in r]


def agrees(quoted, value):
    """quoted (a string as printed) equals value rounded to the quoted precision."""
    q = quoted.replace("**", "")
    m = re.fullmatch(r"(-?)(\d+)(?:\.(\d+))?(?:e([+-]?\d+))?", q)
    if not m:
        return False
    dec = len(m.group(3) or "")
    exp = int(m.group(4) or 0)
    half = 0.5 * 10.0 ** (exp - dec)
    return abs(float(q) - value) <= half * (1 + 1e-9) + 1e-15


def main():
    out, root = sys.argv[1], sys.argv[2]
    p = lambda n: os.path.join(out, n)

    # --- values derived from the runs
    rob, rob0 = sim(p("paper-sec4-simulation.txt")), sim(p("paper-sec4-robust-w0.txt"))
    bl0, bl5 = sim(p("paper-sec4-baseline-w0.txt")), sim(p("paper-sec4-baseline-w05.txt"))
    smp = sim(p("paper-sec4-sampled-proxy.txt"))
    rho = num(smp["text"], r"spectral radius (\S+) stable", "sampled spectral radius")
    sec42 = read(p("paper-sec4-sec42-analyze.txt"))
    tmax = num(sec42, r"largest stable sample period: (\S+) s", "largest stable T")
    ff_amp = max(float(x) for x in re.findall(r"amplitude over \[0, 60\] s: (\S+) m", sec42))
    fT = {T: sim(p(f"paper-sec4-sampled-proxy-T{T}.txt"))["final"] for T in ("0.005", "0.01", "0.02")}
    idx, rows = columns(p("paper-sec4.csv"))
    peak = {d: max(abs(r[idx[f"u{d}_{a}"]]) for r in rows for a in "xyz") for d in range(1, 5)}
    top = max(peak, key=peak.get)
    t_top = next(r[0] for r in rows if max(abs(r[idx[f"u{top}_{a}"]]) for a in "xyz") == peak[top])
    idx, rows = columns(p("paper-sec4-baseline-w05.csv"))
    late = [r for r in rows if r[0] >= 40 - 1e-9]
    amp = {a: max(abs(r[idx[f"e{d}_{a}"]]) for r in late for d in range(1, 5)) for a in "xz"}
    y_off = late[-1][idx["e1_y"]]
    if abs(peak[top] - rob["peak_u"]) > 0.01:
        fail(f"peak |u| from the CSV {peak[top]} differs from simulate's {rob['peak_u']}")

    # --- 1. SUMMARY.md
    summary = read(p("SUMMARY.md"))
    table = {}
    for line in summary.splitlines():
        if line.startswith("| ") and not line.startswith("| paper figure") and not line.startswith("| variant"):
            cells = [c.strip() for c in re.split(r"(?<!\\)\|", line)[1:-1]]
            table.setdefault(cells[0], cells)
    s2 = lambda x: f"{x:.2f} s" if x is not None else "not settled"
    g3 = lambda x: f"{x:.3g}"
    want = {
        "Fig. 2": ["Assumption 1 and 2 PASS: yes", "up to the lost signs: yes"],
        "delta(L1)": ["delta(L1) = 1", "mu_theta > 0"],
        "internal model": ["l^4 + 0.25 l^2", "All checks PASS"],
        "Fig. 3": [f"{rob['peak_u']:.2f} m/s^2", f"about {rob['peak_u'] / 9.80665:.0f} g", f"drone {top}", f"t = {t_top:.2f} s"],
        "Fig. 4": ["to 100.000 m"],
        "Fig. 5(a)": [f"{g3(rob0['final'])} m at 60 s", f"settling {s2(rob0['settling'])}"],
        "Fig. 5(b)": [f"{g3(rob['final'])} m at 60 s", f"settling {s2(rob['settling'])}"],
        "Fig. 6(a)": [f"{g3(bl0['final'])} m at 60 s"],
        "Fig. 6(b)": [f"{bl5['final']:.1f} m", f"<= {amp['x']:.1f} m", f"<= {amp['z']:.1f} m", f"e_y = {y_off:.2f} m",
                      f"amplitude {ff_amp:.2f} m"],
        "Sec. 4.2.1": [f"spectral radius {rho:.5f}", f"largest stable T = {tmax:.4f} s"],
        "Fig. 9": [f"{smp['peak_u']:.2f} m/s^2"],
        "Fig. 10": [f"settling {s2(smp['settling'])}", f"{smp['final']:.3f} m",
                    " / ".join(f"{fT[T]:.3g}" for T in ("0.005", "0.01", "0.02"))],
        "Fig. 11": ["|p_i - r0| at t = 60 s"],
        "Sec. 4.1 conclusion": [s2(rob["settling"]), s2(rob0["settling"])],
    }
    for key, subs in want.items():
        row = next((c for k, c in table.items() if key in k), None)
        if row is None:
            fail(f"SUMMARY.md has no row for {key}")
            continue
        if len(row) != 5 or not all(row):
            fail(f"SUMMARY.md row {key}: {len(row)} cells or an empty one: {row}")
            continue
        ours = row[2].replace("\\|", "|")
        for s in subs:
            if s not in ours:
                fail(f"SUMMARY.md row {key}: expected '{s}' in: {ours}")
        if key.startswith("Fig. 5") or key.startswith("Fig. 6(a)"):
            if row[3] != "reproduced":
                fail(f"SUMMARY.md row {key}: verdict '{row[3]}'")
    # the sensitivity table: a row per variant with its peak input and settling time
    for v, name in (("nominal", "paper (w_i = 0.5"), ("w-0.5", "w_i = -0.5"), ("obs-nested", "observer split"),
                    ("swap-xz", "x and z pole lists")):
        r = sim(p(f"paper-sec4-sens-{v}-robust.txt"))
        line = next((l for l in summary.splitlines() if l.startswith("| " + name)), None)
        if line is None:
            fail(f"SUMMARY.md sensitivity table has no row '{name}'")
            continue
        for s in (f"{r['peak_u']:.2f} m/s^2", s2(r["settling"]), f"{g3(r['final'])} m"):
            if s not in line:
                fail(f"SUMMARY.md sensitivity row {v}: expected '{s}'")
        with open(p(f"paper-sec4-sens-{v}-W.csv")) as f:
            for row in list(csv.reader(f))[1:]:
                w = f"W_{row[0]} = [{float(row[1]):.3f}, {float(row[2]):.3f}]"
                if w not in line:
                    fail(f"SUMMARY.md sensitivity row {v}: expected '{w}'")
        if r["final"] > 0.01 * r["e0"]:
            fail(f"the robust law does not converge in variant {v} (final {r['final']} m)")

    # --- 2. numbers quoted in the docs: (file, pattern with the number as group 1, value)
    S = lambda f: os.path.join(root, f)
    quotes = [
        ("README.md", r"max\|e\| final: (\S+) m at t = 60 s", rob["final"]),
        ("README.md", r"settling time \(1 % of initial max\|e\|\): (\S+) s", rob["settling"]),
        ("README.md", r"peak \|u\|: (\S+) m/s\^2", rob["peak_u"]),
        ("README.md", r"network abscissa: (\S+) stable", rob["abscissa"]),
        ("README.md", r"peak input (\S+) m/s\^2", rob["peak_u"]),
        ("README.md", r"settles at (\S+) s \(sampled", smp["settling"]),
        ("README.md", r"robust law settles in (\S+) s", rob["settling"]),
        ("README.md", r"initial\s+(\S+) m\)", rob["e0"]),
        ("README.md", r"\(about (\S+) g: the linear", rob["peak_u"] / 9.80665),
        ("studies/paper-sec4/README.md", r"starts at \*\*(\S+) m\*\*", rob["e0"]),
        ("studies/paper-sec4/README.md", r"and is \*\*(\S+) m\*\* at t = 60 s", rob["final"]),
        ("studies/paper-sec4/README.md", r"from \*\*t = (\S+) s\*\* on", rob["settling"]),
        ("studies/paper-sec4/README.md", r"drone 1 \*\*(\S+) m/s\^2\*\*", peak[1]),
        ("studies/paper-sec4/README.md", r"drone 2 \*\*(\S+)\*\*", peak[2]),
        ("studies/paper-sec4/README.md", r"drone 3 \*\*(\S+)\*\*", peak[3]),
        ("studies/paper-sec4/README.md", r"drone 4 \*\*(\S+)\*\* \(about", peak[4]),
        ("studies/paper-sec4/README.md", r"\(about (\S+) g, t = ", rob["peak_u"] / 9.80665),
        ("studies/paper-sec4/README.md", r"g, t = (\S+) s\)", t_top),
        ("studies/paper-sec4/README.md", r"rate of the network abscissa, (\S+) 1/s", rob["abscissa"]),
        ("studies/paper-sec4/README.md", r"w_i = 0 \(Fig. 5\(a\)\): max\|e\| \*\*(\S+) m\*\*", rob0["final"]),
        ("studies/paper-sec4/README.md", r"settling \*\*(\S+) s\*\*: the same", rob0["settling"]),
        ("studies/paper-sec4/README.md", r"with w_i = 0 max\|e\| \*\*(\S+) m\*\*", bl0["final"]),
        ("studies/paper-sec4/README.md", r"w_i = 0.5 a persistent error, max\|e\| \*\*(\S+) m\*\*", bl5["final"]),
        ("studies/paper-sec4/README.md", r"y offset of \*\*(\S+) m\*\*", y_off),
        ("studies/paper-sec4/README.md", r"at most\s+\*\*(\S+) m\*\* in x", amp["x"]),
        ("studies/paper-sec4/README.md", r"\*\*(\S+) m\*\* in z", amp["z"]),
        ("studies/paper-sec4/README.md", r"amplitude \*\*(\S+) m\*\* \(docs", ff_amp),
        ("studies/paper-sec4/README.md", r"scenario reaches (\S+) m:", rob["final"]),
        ("studies/paper-sec4/README.md", r"spectral radius \*\*(\S+)\*\*", rho),
        ("studies/paper-sec4/README.md", r"stable T is \*\*(\S+) s\*\*", tmax),
        ("studies/paper-sec4/README.md", r"settling time \*\*(\S+) s\*\*", smp["settling"]),
        ("studies/paper-sec4/README.md", r"\(continuous: (\S+) s\)", rob["settling"]),
        ("studies/paper-sec4/README.md", r"max\|e\| at 60 s \*\*(\S+) m\*\*", smp["final"]),
        ("studies/paper-sec4/README.md", r"\*\*(\S+) m\*\* at T = 0.005 s", fT["0.005"]),
        ("studies/paper-sec4/README.md", r"\*\*(\S+) m\*\* at\s+0.02 s", fT["0.02"]),
        ("docs/sampled-data.md", r"Largest stable T = (\S+) s", tmax),
        ("docs/sampled-data.md", r"T = 0.01: (\S+) m, 0.005", fT["0.01"]),
        ("docs/sampled-data.md", r"0.005: (\S+) m,", fT["0.005"]),
        ("docs/sampled-data.md", r"^\| 0.01 \| (\S+) stable", rho),
        ("docs/simulation.md", r"predicted amplitude \*\*(\S+) m\*\*", ff_amp),
        ("docs/simulation.md", r"peak \|u\|: (\S+) m/s\^2", rob["peak_u"]),
    ]
    # docs/robustness.md's table of W_i and margins, studies/robustness/README.md's W_1 and W_4
    with open(p("paper-sec4-sens-nominal-W.csv")) as f:
        W = {int(r[0]): [float(x) for x in r[1:5]] for r in list(csv.reader(f))[1:]}
    for d, (lo, hi, margin, at) in W.items():
        row = rf"^\| {d} \| \d+ \| \[(\S+), \S+\] \|"
        quotes += [("docs/robustness.md", row, lo),
                   ("docs/robustness.md", rf"^\| {d} \| \d+ \| \[\S+, (\S+)\] \|", hi),
                   ("docs/robustness.md", rf"^\| {d} \| \d+ \| \[\S+, \S+\] \| \[\S+, \S+\] \| (\S+) \|", margin)]
    for d in (1, 4):
        quotes += [("studies/robustness/README.md", rf"W_{d} = \[(\S+),", W[d][0]),
                   ("studies/robustness/README.md", rf"W_{d} = \[\S+,\s+(\S+)\]", W[d][1])]
    for f, pat, value in quotes:
        m = re.search(pat, read(S(f)), re.M)
        if not m:
            fail(f"{f}: the quoted number /{pat}/ is missing (text changed? update the check)")
        elif value is None or not agrees(m.group(1), value):
            fail(f"{f}: quotes {m.group(1)} for /{pat}/, the run gives {value}")
    n = len(want) + len(quotes)
    if failures:
        print(f"{len(failures)} check(s) failed")
        sys.exit(1)
    print(f"paper_summary: SUMMARY.md rows and {len(quotes)} quoted numbers agree with the runs ({n} groups)")


if __name__ == "__main__":
    main()
