import numpy as np
import pytest

import formpursuit as fp
from conftest import read_csv, same


def test_robust_paper(cli, paper, tmp_path):
    out, curve = tmp_path / "W.csv", tmp_path / "curve.csv"
    text = cli("robust", "--w-min", -5, "--w-max", 5, "--out", out, "--curve", curve, "--curve-points", 101).decode()
    r = fp.robust(paper, w_min=-5, w_max=5, out=tmp_path / "py.csv", curve=tmp_path / "pyc.csv", curve_points=101)
    columns, values = read_csv(out)
    assert r.columns == columns and same(r.values, values)
    assert (tmp_path / "py.csv").read_bytes() == out.read_bytes()
    assert (tmp_path / "pyc.csv").read_bytes() == curve.read_bytes()
    w, a = r.curve(101)
    cc, cv = read_csv(curve)
    assert same(w, cv[:, 0]) and same(a, cv[:, 1:]) and a.shape == (101, 4)
    assert text.startswith(r.text)
    assert set(r.intervals) == {1, 2, 3, 4}
    lo, hi, margin, at = r.intervals[3][0]
    assert lo < 0.5 < hi and margin > 0
    assert list(r.to_pandas().columns) == columns


def test_robust_swarm_default_range(cli, swarm, tmp_path):
    s, path = swarm
    out = tmp_path / "W.csv"
    cli("robust", path, "--out", out)
    r = fp.robust(s)
    assert same(r.values, read_csv(out)[1])


def test_sweep(cli, paper, tmp_path):
    out = tmp_path / "cli.csv"
    cli("sweep", "--param", "w_3", "--from", -3, "--to", 6, "--count", 10, "--out", out)
    r = fp.sweep(paper, "w_3", -3, 6, 10)
    columns, values = read_csv(out)
    assert r.columns == columns and same(r.values, values)
    assert r.stable_points == int(values[:, columns.index("stable")].sum())
    assert r.values.shape == (10, len(columns)) and r.values.dtype == np.float64


def test_sweep_of_values(paper):
    a = fp.sweep(paper, "w_3", np.arange(-3.0, 7.0))
    assert same(a.values, fp.sweep(paper, "w_3", -3, 6, 10).values)
    assert same(fp.sweep(paper, "mu_eta", [2.5]).values, fp.sweep(paper, "mu_eta", 2.5, 2.5, 1).values)
    with pytest.raises(fp.UsageError, match="equally spaced"):
        fp.sweep(paper, "w_3", [0.0, 1.0, 5.0])
    with pytest.raises(TypeError):
        fp.sweep(paper, "w_3", 0.0, 1.0)


def test_sweep_period(cli, paper, tmp_path):
    out = tmp_path / "cli.csv"
    cli("sweep", "--param", "T", "--from", 0.01, "--to", 0.05, "--count", 3, "--out", out)
    r = fp.sweep(paper, "T", 0.01, 0.05, 3, out=tmp_path / "py.csv")
    assert same(r.values, read_csv(out)[1]) and r.largest_stable_period > 0
    assert (tmp_path / "py.csv").read_bytes() == out.read_bytes()


def test_sweep_swarm_simulated(cli, swarm, tmp_path):
    s, path = swarm
    s2 = s.copy().edit(lambda d: d.setdefault("simulation", {}).update(t_end=5))
    p2 = tmp_path / "short.json"
    p2.write_text(s2.to_json())
    out = tmp_path / "cli.csv"
    cli("sweep", p2, "--param", "mu_eta", "--from", 1, "--to", 4, "--count", 2, "--simulate", "--out", out)
    r = fp.sweep(s2, "mu_eta", 1, 4, 2, simulate=True)
    assert r.columns[-4:] == ["final_error", "settling_time", "peak_u", "saturated_fraction"]
    assert same(r.values, read_csv(out)[1])


def test_montecarlo_any_thread_count(cli, paper, tmp_path):
    out = tmp_path / "cli.csv"
    cli("montecarlo", "--samples", 3000, "--w-dist", "uniform:-2:5", "--mu-eta-dist", "normal:3:0.5",
        "--seed", 11, "--out", out, "--threads", 2)
    columns, values = read_csv(out)
    for threads in (1, 2):
        r = fp.montecarlo(paper, 3000, seed=11, w_dist="uniform:-2:5", mu_eta_dist="normal:3:0.5", threads=threads)
        assert r.columns == columns and same(r.values, values)
        assert r.summary["threads"] == threads
    assert r.summary["samples"] == 3000
    assert r.summary["stable"] == int(values[:, columns.index("stable")].sum())
    assert r.p_stable == r.summary["stable"] / 3000
    lo, hi = r.summary["wilson_interval"]
    assert lo <= r.p_stable <= hi
    assert r.summary["worst"] == int(np.nanargmax(r.column("network_abscissa")))
    assert list(r.to_pandas().columns) == columns


def test_montecarlo_resume_and_file(cli, paper, tmp_path):
    out = tmp_path / "py.csv"
    fp.montecarlo(paper, 600, w_dist="uniform:-1:3", out=out)
    cli_out = tmp_path / "cli.csv"
    cli("montecarlo", "--samples", 600, "--w-dist", "uniform:-1:3", "--out", cli_out)
    assert out.read_bytes() == cli_out.read_bytes()
    # cut the file after 300 rows; resume completes it, and the arrays hold every row
    lines = out.read_text().splitlines(keepends=True)
    out.write_text("".join(lines[:301]))
    r = fp.montecarlo(paper, 600, w_dist="uniform:-1:3", out=out, resume=True)
    assert out.read_bytes() == cli_out.read_bytes()
    assert 0 < r.summary["resumed"] <= 300  # whole digest blocks of the kept rows
    assert same(r.values, read_csv(cli_out)[1])


def test_montecarlo_swarm_simulated(cli, swarm, tmp_path):
    s, path = swarm
    s2 = s.copy().edit(lambda d: d.setdefault("simulation", {}).update(t_end=2))
    p2 = tmp_path / "short.json"
    p2.write_text(s2.to_json())
    out = tmp_path / "cli.csv"
    cli("montecarlo", p2, "--samples", 4, "--w-dist", "normal:0:0.3", "--simulate", "--out", out)
    r = fp.montecarlo(s2, 4, w_dist="normal:0:0.3", simulate=True)
    assert same(r.values, read_csv(out)[1])
