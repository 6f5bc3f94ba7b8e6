import json

import numpy as np
import pytest

import formpursuit as fp
from conftest import ROOT, read_csv, same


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


def test_sweep_of_values(cli, paper, tmp_path):
    a = fp.sweep(paper, "w_3", np.arange(-3.0, 7.0))
    assert same(a.values, fp.sweep(paper, "w_3", -3, 6, 10).values)
    assert same(fp.sweep(paper, "mu_eta", [2.5]).values, fp.sweep(paper, "mu_eta", 2.5, 2.5, 1).values)
    with pytest.raises(TypeError):
        fp.sweep(paper, "w_3", 0.0, 1.0)
    with pytest.raises(fp.UsageError, match="values is empty"):
        fp.sweep(paper, "w_3", [])
    with pytest.raises(fp.UsageError, match="value 2: expected a finite number"):
        fp.sweep(paper, "w_3", [0.0, float("inf")])


def test_sweep_of_arbitrary_values_equals_the_cli(cli, paper, tmp_path):
    # Any values, in their order, repeats allowed: the rows of the CLI's --values, bit for bit.
    values = np.array([5.0, -2.5, 0.1, 0.1, 1e-3, 3.0])
    out = tmp_path / "cli.csv"
    cli("sweep", "--param", "w_3", "--values=" + ",".join(repr(float(v)) for v in values), "--out", out)
    r = fp.sweep(paper, "w_3", values, out=tmp_path / "py.csv")
    columns, rows = read_csv(out)
    assert r.columns == columns and same(r.values, rows)
    assert same(r.values[:, 0], values)
    assert (tmp_path / "py.csv").read_bytes() == out.read_bytes()


def test_sweep_values_of_the_grid_equal_the_cli_grid(cli, paper, tmp_path):
    # The grid's own values (the library's formula, operation for operation) given as values:
    # the same file as the CLI's --from/--to/--count, byte for byte.
    lo, hi, n = -3.0, 6.0, 7
    grid = [lo + (hi - lo) * k / (n - 1) if k + 1 < n else hi for k in range(n)]
    out = tmp_path / "cli.csv"
    cli("sweep", "--param", "w_3", "--from", lo, "--to", hi, "--count", n, "--out", out)
    fp.sweep(paper, "w_3", np.array(grid), out=tmp_path / "py.csv")
    assert (tmp_path / "py.csv").read_bytes() == out.read_bytes()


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
    assert r.columns[-6:] == ["final_error", "settling_time", "peak_u", "converged", "rms_error",
                              "saturated_fraction"]
    assert same(r.values, read_csv(out)[1])


def test_batch_simulate_refuses_an_uncertified_design_unless_forced(cli, tmp_path):
    path = ROOT / "tests" / "data" / "uncertified" / "order-12-target.json"
    s = fp.Scenario.load(str(path))
    with pytest.raises(fp.DesignError, match="montecarlo --simulate refuses to simulate it"):
        fp.montecarlo(s, 2, simulate=True, threads=1)
    with pytest.raises(fp.DesignError, match="sweep --simulate refuses to simulate it"):
        fp.sweep(s, "w", 0, 1, 2, simulate=True)
    out = tmp_path / "cli.csv"
    cli("montecarlo", path, "--samples", 2, "--simulate", "--force", "--threads", 1, "--out", out)
    r = fp.montecarlo(s, 2, simulate=True, force=True, threads=1)
    assert same(r.values, read_csv(out)[1]) and not np.isnan(r.values).any()  # settling_time may be inf
    out = tmp_path / "sweep.csv"
    cli("sweep", path, "--param", "w", "--from", 0, "--to", 1, "--count", 2, "--simulate", "--force", "--out", out)
    assert same(fp.sweep(s, "w", 0, 1, 2, simulate=True, force=True).values, read_csv(out)[1])
    with pytest.raises(fp.UsageError, match="--force applies only with --simulate"):
        fp.sweep(s, "w", 0, 1, 2, force=True)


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


def test_montecarlo_loss_and_seeds_like_the_cli(cli, paper, tmp_path):
    s = paper.copy().edit(lambda d: d.setdefault("simulation", {}).update(t_end=1, sample_period=0.01))
    path = tmp_path / "links.json"
    path.write_text(s.to_json())
    out = tmp_path / "cli.csv"
    cli("montecarlo", path, "--samples", 3, "--simulate", "--vary-seeds", "--loss-dist", "uniform:0:0.5",
        "--seed", 5, "--out", out)
    r = fp.montecarlo(s, 3, seed=5, simulate=True, vary_seeds=True, loss_dist="uniform:0:0.5")
    assert r.columns[-3:] == ["loss", "link_seed", "noise_seed"]
    columns, values = read_csv(out)
    assert columns == r.columns
    assert same(r.values[:, :-2], values[:, :-2])


def test_montecarlo_tau_dist_like_the_cli(cli, paper, tmp_path):
    out = tmp_path / "cli.csv"
    cli("montecarlo", "--samples", 4, "--tau-dist", "uniform:0:0.2", "--seed", 3, "--out", out)
    r = fp.montecarlo(paper, 4, seed=3, tau_dist="uniform:0:0.2")
    assert r.columns[-1] == "tau"
    columns, values = read_csv(out)
    assert columns == r.columns
    assert same(r.values, values)


def test_sweep_tau_like_the_cli(cli, paper, tmp_path):
    out = tmp_path / "cli.csv"
    cli("sweep", "--param", "tau", "--from", 0, "--to", 0.3, "--count", 4, "--out", out)
    r = fp.sweep(paper, "tau", 0, 0.3, 4)
    columns, values = read_csv(out)
    assert columns == r.columns
    assert same(r.values, values)


def test_montecarlo_p_converged_like_the_cli(cli, paper, tmp_path):
    out = tmp_path / "cli.csv"
    text = cli("montecarlo", "--samples", 6, "--seed", 2, "--w-dist", "normal:0.5:1", "--simulate", "--out", out).decode()
    r = fp.montecarlo(paper, 6, seed=2, w_dist="normal:0.5:1", simulate=True)
    columns, values = read_csv(out)
    converged = int(values[:, columns.index("converged")].sum())
    s = r.summary
    assert s["runs"] == 6 and s["converged"] == converged and r.p_converged == converged / 6
    lo, hi = s["converged_wilson_interval"]
    assert f"P(converged) = {r.p_converged:.6g} ({converged} of 6 runs" in text
    assert f"95 % Wilson interval [{lo:.6g}, {hi:.6g}]" in text
    # The runs' rms_error: mean, sd and the 95 % interval of the mean, as the CLI prints them.
    rms = values[:, columns.index("rms_error")]
    assert s["rms_error_diverged"] == int(np.isinf(rms).sum())  # counted apart, not in the mean
    rms = rms[np.isfinite(rms)]
    assert s["rms_error_mean"] == pytest.approx(rms.mean(), rel=1e-13)  # summation order differs
    assert s["rms_error_sd"] == pytest.approx(rms.std(ddof=1), rel=1e-12)
    lo, hi = s["rms_error_interval"]
    assert f"rms_error: mean {s['rms_error_mean']:.6g} m" in text
    assert f"95 % confidence interval of the mean [{lo:.6g}, {hi:.6g}] m" in text
    assert (f"{s['rms_error_diverged']} diverged runs" in text) == (s["rms_error_diverged"] > 0)
    assert s["rms_error_per_sigma_p"] is None  # no noise block
    plain = fp.montecarlo(paper, 6, seed=2, w_dist="normal:0.5:1")
    assert plain.summary["runs"] == 0 and plain.p_converged is None
    assert plain.summary["rms_error_mean"] is None and plain.summary["rms_error_interval"] is None


def _short_file(scenario, tmp_path, name, t_end):
    """The scenario with simulation.t_end = t_end, and its file (for the CLI)."""
    s = scenario.copy().edit(lambda d: d.setdefault("simulation", {}).update(t_end=t_end))
    path = tmp_path / name
    path.write_text(s.to_json())
    return s, path


def _run_metrics(summary):
    """A simulate summary's numbers in the order of the batch rows' run columns."""
    return [summary["final_error"], summary["settling_time"], summary["peak_u"], float(summary["converged"]),
            summary["rms_error"], summary["saturated_fraction"]]


def test_sweep_u_max_like_the_cli_and_simulate(cli, paper, tmp_path):
    s, path = _short_file(paper, tmp_path, "short.json", 0.5)
    out = tmp_path / "cli.csv"
    cli("sweep", path, "--param", "u_max", "--values", "50,inf", "--simulate", "--out", out)
    r = fp.sweep(s, "u_max", [50, float("inf")], simulate=True)
    columns, values = read_csv(out)
    assert columns == r.columns and columns[-1] == "saturated_fraction"
    assert same(r.values, values)
    assert values[1, 0] == float("inf")
    # Each point is simulate(u_max=V) bit for bit; inf is the unlimited run.
    first = columns.index("final_error")
    for row, u_max in zip(r.values, (50.0, float("inf"))):
        assert same(row[first:first + 6], _run_metrics(fp.simulate(s, u_max=u_max).summary))
    with pytest.raises(fp.UsageError, match="--simulate"):
        fp.sweep(s, "u_max", [50])


def test_montecarlo_u_max_dist_like_the_cli_and_simulate(cli, paper, tmp_path):
    s, path = _short_file(paper, tmp_path, "short.json", 0.5)
    out = tmp_path / "cli.csv"
    cli("montecarlo", path, "--samples", 3, "--seed", 4, "--simulate", "--u-max-dist", "uniform:20:200", "--out", out)
    r = fp.montecarlo(s, 3, seed=4, simulate=True, u_max_dist="uniform:20:200")
    columns, values = read_csv(out)
    assert columns == r.columns and columns[-1] == "u_max"
    assert same(r.values, values)
    first = columns.index("final_error")
    for row in r.values:
        assert same(row[first:first + 6], _run_metrics(fp.simulate(s, u_max=row[-1]).summary))
    with pytest.raises(fp.UsageError, match="u-max-dist|u_max_dist"):
        fp.montecarlo(s, 3, u_max_dist="fixed:50")


def test_montecarlo_vary_seeds_switching_like_the_cli_and_simulate(cli, tmp_path):
    fixture = ROOT / "tests" / "data" / "switching" / "joint.json"
    d = fp.Scenario.load(fixture).to_dict()
    del d["switching"]["schedule"], d["switching"]["period"]
    d["switching"]["random"] = {"dwell": 0.5, "seed": 3}
    d["simulation"]["t_end"] = 4
    path = tmp_path / "random.json"
    s = fp.Scenario.from_json(json.dumps(d), source="random.json")
    path.write_text(s.to_json())
    out = tmp_path / "cli.csv"
    cli("montecarlo", path, "--samples", 3, "--seed", 9, "--simulate", "--vary-seeds", "--out", out)
    r = fp.montecarlo(s, 3, seed=9, simulate=True, vary_seeds=True)
    columns, values = read_csv(out)
    assert columns == r.columns and columns[-1] == "switch_seed"
    # The seeds are whole numbers up to 2**64 - 1: compared as the CSV's digits.
    assert same(r.values[:, :-3], values[:, :-3])
    seeds = [int(line.split(",")[-1]) for line in out.read_text().splitlines()[1:]]
    first = columns.index("final_error")
    for row, seed in zip(r.values, seeds):
        assert same(row[first:first + 6], _run_metrics(fp.simulate(s, switch_seed=seed).summary))
    assert len(set(seeds)) == 3


def test_sweep_anti_windup_like_the_cli(cli, paper, tmp_path):
    s, path = _short_file(paper, tmp_path, "short.json", 0.5)
    out = tmp_path / "cli.csv"
    cli("sweep", path, "--param", "u_max", "--values", "50", "--simulate", "--anti-windup", "observer", "--out", out)
    r = fp.sweep(s, "u_max", [50], simulate=True, anti_windup="observer")
    assert same(r.values, read_csv(out)[1])
    assert not same(r.values, fp.sweep(s, "u_max", [50], simulate=True).values)
    first = r.columns.index("final_error")
    assert same(r.values[0, first:first + 6], _run_metrics(fp.simulate(s, u_max=50, anti_windup="observer").summary))
    with pytest.raises(fp.UsageError, match="anti_windup"):
        fp.montecarlo(s, 2, anti_windup="observer")
