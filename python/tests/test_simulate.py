import numpy as np
import pytest

import formpursuit as fp
from conftest import read_csv, same


def without_wall_time(text):
    return "\n".join(line for line in text.splitlines() if not line.startswith("wall time:"))


def check_against_cli(run, columns, values):
    assert run.columns == columns
    assert same(run.t, values[:, 0])
    assert same(run.values, values[:, 1:])
    n, big_n = len(run.t), len(run.ids)
    for k, q in enumerate(("p", "v", "u", "e", "eta", "rhat")):
        for j, i in enumerate(run.ids):
            for a, axis in enumerate("xyz"):
                assert same(getattr(run, q)[:, j, a], values[:, columns.index(f"{q}{i}_{axis}")])
    assert same(run.r0, values[:, [columns.index(f"r0_{a}") for a in "xyz"]])


def test_paper_bit_for_bit(cli, paper, tmp_path):
    csv = tmp_path / "cli.csv"
    stdout = cli("simulate", "--out", csv).decode()
    out = tmp_path / "py.csv"
    run = fp.simulate(paper, out=out)
    columns, values = read_csv(csv)
    check_against_cli(run, columns, values)
    assert out.read_bytes() == csv.read_bytes()
    # the summary lines are the CLI's but for the wall time and the CSV's name
    assert without_wall_time(run.summary_text).replace(str(out), str(csv)) == without_wall_time(stdout)
    s = run.summary
    assert s["outputs"] == 1201 and s["t_end"] == 60.0 and s["integrator"] == "expm"
    assert s["ids"] == [1, 2, 3, 4] and not s["diverged"] and not s["unstable"]
    assert s["csv_path"] == str(out) and s["csv_drones"] == 4
    assert s["final_error"] < 1e-5 and 0 < s["settling_time"] < 60


def test_shapes_dtypes_views_and_pandas(paper):
    run = fp.simulate(paper, t_end=2, dt=0.1)
    n = 21
    assert run.t.shape == (n,) and run.t.dtype == np.float64
    for q in ("p", "v", "u", "e", "eta", "rhat"):
        a = getattr(run, q)
        assert a.shape == (n, 4, 3) and a.dtype == np.float64
        assert np.shares_memory(a, run.values)  # a view, not a copy
        assert not a.flags.writeable
    assert run.r0.shape == (n, 3) and np.shares_memory(run.r0, run.values)
    assert run.values.shape == (n, 18 * 4 + 3)
    df = run.to_pandas()
    assert list(df.columns) == run.columns and df.shape == (n, 1 + 18 * 4 + 3)
    assert same(df["p3_y"].to_numpy(), run.p[:, 2, 1])
    assert same(df["t"].to_numpy(), run.t)
    assert "Run(scenario='paper-sec4'" in repr(run)


@pytest.mark.parametrize("options, args", [
    (dict(method="expm", t_end=10), ["--method", "expm", "--t-end", 10]),
    (dict(coords="error", t_end=10, rtol=1e-8, atol=1e-9), ["--coords", "error", "--t-end", 10, "--rtol", 1e-8, "--atol", 1e-9]),
    (dict(controller="feedforward", t_end=10, method="adams"), ["--controller", "feedforward", "--t-end", 10, "--method", "adams"]),
    (dict(sample_period=0.01, t_end=5), ["--sample-period", 0.01, "--t-end", 5]),
    (dict(drones_out=[3, 1], t_end=5, dt=0.25), ["--drones-out", "3,1", "--t-end", 5, "--dt", 0.25]),
    (dict(u_max=50, t_end=5), ["--u-max", 50, "--t-end", 5]),
    (dict(u_max=50, anti_windup="observer", t_end=5), ["--u-max", 50, "--anti-windup", "observer", "--t-end", 5]),
    (dict(u_max=50, sample_period=0.01, t_end=3), ["--u-max", 50, "--sample-period", 0.01, "--t-end", 3]),
    (dict(tau=0.05, t_end=5), ["--tau", 0.05, "--t-end", 5]),
    (dict(tau=0.05, coords="error", t_end=5), ["--tau", 0.05, "--coords", "error", "--t-end", 5]),
    (dict(tau=0.05, sample_period=0.01, t_end=3), ["--tau", 0.05, "--sample-period", 0.01, "--t-end", 3]),
    (dict(sample_period=0.01, t_end=2, loss=0.3, loss_policy="hold", delay_samples=2, link_seed=4,
          noise_p=0.1, noise_v=0.05, noise_seed=3),
     ["--sample-period", 0.01, "--t-end", 2, "--loss", 0.3, "--loss-policy", "hold", "--delay-samples", 2,
      "--link-seed", 4, "--noise-p", 0.1, "--noise-v", 0.05, "--noise-seed", 3]),
    # A limit with noise and lossy links (the exact sampled propagator clips the held input),
    # with and without the sampled observer anti-windup.
    (dict(sample_period=0.01, t_end=2, u_max=50, noise_p=0.1, noise_v=0.05, noise_seed=3),
     ["--sample-period", 0.01, "--t-end", 2, "--u-max", 50, "--noise-p", 0.1, "--noise-v", 0.05, "--noise-seed", 3]),
    (dict(sample_period=0.01, t_end=2, u_max=50, anti_windup="observer", loss=0.2, noise_p=0.1, tau=0.05),
     ["--sample-period", 0.01, "--t-end", 2, "--u-max", 50, "--anti-windup", "observer", "--loss", 0.2,
      "--noise-p", 0.1, "--tau", 0.05]),
    (dict(u_max=50, anti_windup="observer", sample_period=0.01, t_end=3),
     ["--u-max", 50, "--anti-windup", "observer", "--sample-period", 0.01, "--t-end", 3]),
    (dict(method="bdf", klu_ordering="amd", t_end=5), ["--method", "bdf", "--klu-ordering", "amd", "--t-end", 5]),
])
def test_options_like_the_cli(cli, paper, tmp_path, options, args):
    csv = tmp_path / "cli.csv"
    cli("simulate", "--out", csv, *args)
    run = fp.simulate(paper, **options)
    check_against_cli(run, *read_csv(csv))


def test_no_drones_and_verify(cli, paper):
    run = fp.simulate(paper, t_end=1, drones_out="none", verify=True)
    assert run.ids == [] and run.p.shape == (21, 0, 3) and run.r0.shape == (21, 3)
    assert run.summary["verification"]["relative_error"] < 1e-6


def test_generated_swarm_bit_for_bit(cli, swarm, tmp_path):
    s, path = swarm
    csv = tmp_path / "cli.csv"
    cli("simulate", path, "--t-end", 20, "--out", csv)
    run = fp.simulate(s, t_end=20)
    check_against_cli(run, *read_csv(csv))
    assert run.p.shape == (401, 12, 3)


def test_export_system(cli, paper, tmp_path):
    run = fp.simulate(paper, t_end=1, export_system=tmp_path / "py")
    cli("simulate", "--t-end", 1, "--export-system", tmp_path / "cli")
    assert run.export["dim"] == 144 and run.export["reference"]
    for name in ("A.mtx", "x0.txt", "times.txt", "reference.txt"):
        assert (tmp_path / "py" / name).read_bytes() == (tmp_path / "cli" / name).read_bytes()


def test_actuator_limit_summary(paper):
    run = fp.simulate(paper, t_end=3, u_max=50)
    s = run.summary
    assert s["integrator"] == "cvode-bdf-saturated" and s["input_limits"] == [50.0] * 4
    assert 0 < s["saturated_fraction"] <= 1 and s["last_saturation_time"] is not None
    free = fp.simulate(paper, t_end=3, u_max=float("inf")).summary
    assert free["input_limits"] == [] and free["saturated_fraction"] == 0 and free["last_saturation_time"] is None
    with pytest.raises(fp.UsageError):
        fp.simulate(paper, t_end=3, u_max=50, coords="error")


def test_actuator_limit_with_noise(paper):
    # The lossy / noisy sampled law runs on the exact transition, which clips the held input.
    s = fp.simulate(paper, t_end=1, sample_period=0.01, loss=0.1, noise_p=0.1, u_max=50).summary
    assert s["integrator"] == "sampled-exact-links" and s["input_limits"] == [50.0] * 4
    assert 0 < s["saturated_fraction"] <= 1 and s["last_saturation_time"] is not None
    with pytest.raises(fp.UsageError):  # the CVODE sampled integrator runs neither links nor noise
        fp.simulate(paper, t_end=1, sample_period=0.01, noise_p=0.1, u_max=50, method="bdf")


def test_run_metrics_in_the_summary(paper):
    run = fp.simulate(paper, t_end=30, dt=0.5)
    assert run.summary["converged"] is True
    e = np.abs(run.e).max(axis=(1, 2))
    half = e[len(e) // 2:]
    assert abs(run.summary["rms_error"] - np.sqrt(np.mean(half ** 2))) <= 1e-12 * run.summary["rms_error"]


def test_links_need_the_sampled_law(paper):
    with pytest.raises(fp.UsageError):
        fp.simulate(paper, t_end=1, loss=0.1)
    with pytest.raises(fp.UsageError):
        fp.simulate(paper, t_end=1, sample_period=0.01, loss=1.5)


def test_inner_loop_lag(paper):
    s = fp.simulate(paper, t_end=2, tau=0.05).summary
    assert s["lags"] == [0.05] * 4 and s["state_dim"] == 156
    assert fp.simulate(paper, t_end=2, tau=0).summary["lags"] == []
    with pytest.raises(fp.UsageError, match="--tau|tau"):
        fp.simulate(paper, t_end=1, tau=-1)


def test_klu_ordering(paper):
    """colamd is the option absent bit for bit; amd agrees to the integrator's tolerance."""
    absent = fp.simulate(paper, method="bdf", t_end=5)
    colamd = fp.simulate(paper, method="bdf", t_end=5, klu_ordering="colamd")
    amd = fp.simulate(paper, method="bdf", t_end=5, klu_ordering="amd")
    assert same(absent.values, colamd.values)
    # rtol = atol = 1e-10 per step; other pivots change only the solves' rounding (values ~1e3).
    assert np.max(np.abs(amd.values - absent.values)) <= 1e-6 * np.max(np.abs(absent.values))
    with pytest.raises(fp.UsageError, match="klu_ordering='amd'"):
        fp.simulate(paper, t_end=1, linear_solver="gmres", klu_ordering="amd")
    with pytest.raises(fp.UsageError, match="klu_ordering"):
        fp.simulate(paper, t_end=1, klu_ordering="metis")
