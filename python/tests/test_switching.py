"""Switching topologies (model.md section 10): the scenario block is inherited through the
Scenario's JSON, and analyze / simulate give the CLI's numbers."""

import json

import formpursuit as fp
from conftest import ROOT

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
