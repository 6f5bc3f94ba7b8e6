"""Switching topologies (model.md section 10): the scenario block is inherited through the
Scenario's JSON, and analyze / simulate give the CLI's numbers."""

import json

import pytest

import formpursuit as fp
from conftest import ROOT, read_csv, same

FIXTURE = ROOT / "tests" / "data" / "switching" / "joint.json"


def test_switching_round_trips_and_analyzes_like_the_cli(cli):
    s = fp.Scenario.load(FIXTURE)
    again = fp.Scenario.from_json(s.to_json(), source=s.name)
    assert again == s
    assert s.to_dict()["switching"]["period"] == 1
    assert s.edges == []  # the top-level edges are omitted
    report = fp.analyze(s).to_dict()
    assert report == json.loads(cli("analyze", FIXTURE, "--json", "-"))
    assert report["rho_eta"] < 1 and report["rho_theta"] < 1 and report["switched_converges"]
    assert [g["unreachable"] for g in report["switching"]["graphs"]] == [[3], [2]]


def test_switching_simulates(cli):
    s = fp.Scenario.load(FIXTURE)
    run = fp.simulate(s, t_end=5, dt=0.5)
    assert run.summary["integrator"] == "switched-expm"
    assert len(run.t) == 11


def _random_file(tmp_path):
    """The fixture with random switching (dwell 0.5 s, seed 3) instead of its schedule."""
    d = json.loads(fp.Scenario.load(FIXTURE).to_json())
    del d["switching"]["schedule"], d["switching"]["period"]
    d["switching"]["random"] = {"dwell": 0.5, "seed": 3}
    path = tmp_path / "random.json"
    path.write_text(json.dumps(d))
    return path


def test_switch_seed_like_the_cli(cli, tmp_path):
    path = _random_file(tmp_path)
    s = fp.Scenario.load(path)
    out = tmp_path / "cli.csv"
    cli("simulate", path, "--t-end", 4, "--dt", 0.1, "--switch-seed", 5, "--out", out)
    run = fp.simulate(s, t_end=4, dt=0.1, switch_seed=5)
    columns, values = read_csv(out)
    table = run.to_pandas()
    assert list(table.columns) == columns
    assert same(table.to_numpy(), values)
    assert "random dwell 0.5 s, seed 5, 2 graphs" in run.summary_text
    # Another seed is another schedule; the file's seed is the default.
    assert not same(fp.simulate(s, t_end=4, dt=0.1).e, run.e)
    with pytest.raises(fp.UsageError, match="switch_seed"):
        fp.simulate(fp.Scenario.load(FIXTURE), t_end=1, switch_seed=5)


def test_sweep_period_and_dwell_like_the_cli(cli, tmp_path):
    out = tmp_path / "period.csv"
    cli("sweep", FIXTURE, "--param", "period", "--values", "1,12", "--out", out)
    r = fp.sweep(fp.Scenario.load(FIXTURE), "period", [1, 12])
    columns, values = read_csv(out)
    assert r.columns == columns and columns[-2:] == ["rho_eta", "rho_theta"]
    assert same(r.values, values)
    assert r.stable_points == 1
    path = _random_file(tmp_path)
    out = tmp_path / "dwell.csv"
    cli("sweep", path, "--param", "dwell", "--values", "0.25,1", "--simulate", "--out", out)
    r = fp.sweep(fp.Scenario.load(path), "dwell", [0.25, 1], simulate=True)
    assert same(r.values, read_csv(out)[1])
    with pytest.raises(fp.UsageError, match="--simulate"):
        fp.sweep(fp.Scenario.load(path), "dwell", [0.25, 1])
