#!/usr/bin/env python3
"""Helpers of the paper-sec4 study (python3 standard library only).

  scenario.py variant IN.json OUT.json [--w W] [--split swap-xz|obs-nested|contiguous]
      writes a copy of the scenario with every w_i = W and/or the second pole assignment
      (--split swap-xz): the same controller and observer poles, dealt round robin as in
      model.md section 5 (real poles only), but with the x and z axes' lists exchanged
      (the slowest poles -0.5 and -1 go to z instead of x), written in the per-axis form of
      docs/scenario-format.md. --split obs-nested: the controller poles as given, the six
      observer poles paired from the outside in (x: the slowest and the fastest, -1 -4;
      y: -2 -3.5; z: -2.5 -3) instead of the round robin's x -1 -3, y -2 -3.5, z -2.5 -4.
      --split contiguous: the slowest third of each list to x, the next to y, the fastest to z.
  scenario.py digraph IN.json PREFIX
      writes PREFIX-nodes.dat (x y label kind) and PREFIX-edges.dat (x0 y0 dx dy kind) of the
      communication digraph for gnuplot: node 0 = the target, one node per drone, an arrow
      j -> i for every edge (i receives from j) and a dashed arrow 0 -> i for every seer.
  scenario.py laplacian IN.json
      prints L1 (the blind drones' block of L) row by row, for SUMMARY.md.
"""
import json
import math
import sys


def strip_comments(text):
    """Removes // comments outside strings (the scenario format allows them)."""
    out, i, in_str = [], 0, False
    while i < len(text):
        c = text[i]
        if in_str:
            out.append(c)
            if c == '\\' and i + 1 < len(text):
                out.append(text[i + 1])
                i += 1
            elif c == '"':
                in_str = False
        elif c == '"':
            in_str = True
            out.append(c)
        elif text.startswith('//', i):
            while i < len(text) and text[i] != '\n':
                i += 1
            continue
        else:
            out.append(c)
        i += 1
    return ''.join(out)


def load(path):
    with open(path) as f:
        return json.loads(strip_comments(f.read()))


def deal_swap_xz(poles):
    """model.md section 5's round robin for real poles, with the x and z lists exchanged."""
    if isinstance(poles, dict) or any(not isinstance(p, (int, float)) for p in poles):
        sys.exit("scenario.py: --split swap-xz needs a flat list of real poles")
    s = sorted(poles, key=lambda p: -p)
    return {"x": s[2::3], "y": s[1::3], "z": s[0::3]}


def deal_contiguous(poles):
    """Real poles sorted by real part descending: the first third to x, then y, then z."""
    if isinstance(poles, dict) or any(not isinstance(p, (int, float)) for p in poles):
        sys.exit("scenario.py: --split contiguous needs a flat list of real poles")
    s = sorted(poles, key=lambda p: -p)
    k = len(s) // 3
    return {"x": s[:k], "y": s[k:2 * k], "z": s[2 * k:]}


def deal_nested(poles):
    """Six real poles, sorted by real part descending, paired from the outside in."""
    if isinstance(poles, dict) or len(poles) != 6 or any(not isinstance(p, (int, float)) for p in poles):
        sys.exit("scenario.py: --split obs-nested needs a flat list of six real observer poles")
    s = sorted(poles, key=lambda p: -p)
    return {"x": [s[0], s[5]], "y": [s[1], s[4]], "z": [s[2], s[3]]}


def variant(args):
    src, dst, rest = args[0], args[1], args[2:]
    sc = load(src)
    while rest:
        opt, val, rest = rest[0], rest[1], rest[2:]
        if opt == '--w':
            for d in sc["drones"]:
                d["w"] = float(val)
        elif opt == '--split' and val == 'swap-xz':
            des = sc["design"]
            des["controller_poles"] = deal_swap_xz(des["controller_poles"])
            des["observer_poles"] = deal_swap_xz(des["observer_poles"])
        elif opt == '--split' and val == 'contiguous':
            des = sc["design"]
            des["controller_poles"] = deal_contiguous(des["controller_poles"])
            des["observer_poles"] = deal_contiguous(des["observer_poles"])
        elif opt == '--split' and val == 'obs-nested':
            sc["design"]["observer_poles"] = deal_nested(sc["design"]["observer_poles"])
        else:
            sys.exit(f"scenario.py: unknown option {opt} {val}")
    sc["name"] = sc.get("name", "scenario") + "-variant"
    with open(dst, 'w') as f:
        json.dump(sc, f, indent=1)


def laplacian_blind(sc):
    ids = [d["id"] for d in sc["drones"]]
    blind = [d["id"] for d in sc["drones"] if not d.get("sees_target", False)]
    a = {(i, j): 0.0 for i in ids for j in ids}
    for e in sc["edges"]:
        a[(e["to"], e["from"])] += e.get("weight", 1.0)
    L = {(i, j): (sum(a[(i, k)] for k in ids) if i == j else -a[(i, j)]) for i in ids for j in ids}
    return blind, [[L[(i, j)] for j in blind] for i in blind]


def digraph(args):
    sc, prefix = load(args[0]), args[1]
    drones = sc["drones"]
    n = len(drones)
    pos = {0: (0.0, 3.4)}
    # drones on a circle, drone 1 at the top, clockwise; the target above the circle
    for k, d in enumerate(drones):
        ang = math.pi / 2 - 2 * math.pi * k / n
        pos[d["id"]] = (2.0 * math.cos(ang), 2.0 * math.sin(ang))
    r = 0.32  # node radius in plot units: arrows stop at the rim
    with open(prefix + "-nodes.dat", 'w') as f:
        f.write(f"{pos[0][0]} {pos[0][1]} 0 target\n")
        for d in drones:
            kind = "seer" if d.get("sees_target", False) else "blind"
            f.write(f"{pos[d['id']][0]} {pos[d['id']][1]} {d['id']} {kind}\n")

    def arrow(a, b, kind, f):
        (x0, y0), (x1, y1) = pos[a], pos[b]
        dx, dy = x1 - x0, y1 - y0
        ln = math.hypot(dx, dy)
        ux, uy = dx / ln, dy / ln
        f.write(f"{x0 + r * ux} {y0 + r * uy} {dx - 2 * r * ux} {dy - 2 * r * uy} {kind}\n")

    with open(prefix + "-edges.dat", 'w') as f:
        for e in sc["edges"]:
            arrow(e["from"], e["to"], "edge", f)
        for d in drones:
            if d.get("sees_target", False):
                arrow(0, d["id"], "sensing", f)


def main():
    if len(sys.argv) < 3:
        sys.exit(__doc__)
    cmd, args = sys.argv[1], sys.argv[2:]
    if cmd == 'variant':
        variant(args)
    elif cmd == 'digraph':
        digraph(args)
    elif cmd == 'laplacian':
        blind, L1 = laplacian_blind(load(args[0]))
        print("blind " + " ".join(str(b) for b in blind))
        for row in L1:
            print(" ".join(f"{v:g}" for v in row))
    else:
        sys.exit(__doc__)


if __name__ == '__main__':
    main()
