import json

import pytest

import formpursuit as fp
from conftest import ROOT


def test_paper_matches_the_file(paper, paper_file):
    s = fp.Scenario.load(paper_file)
    assert s == paper
    assert paper.name == "paper-sec4"
    assert paper.ids == [1, 2, 3, 4] and paper.seers == [1]
    assert paper.w == {1: 0.5, 2: 0.5, 3: 0.5, 4: 0.5}
    assert paper.gains == {"mu_eta": 3.0, "mu_theta": 20.0}
    assert paper.simulation == {"t_end": 60.0, "dt": 0.05, "rtol": 1e-10, "atol": 1e-10}
    assert (1, 2, 1.0) in paper.edges
    assert "Scenario(name='paper-sec4'" in repr(paper)


def test_to_json_round_trips(paper, swarm):
    for s in (paper, swarm[0]):
        again = fp.Scenario.from_json(s.to_json(), source=s.name)
        assert again == s and again.name == s.name
        assert json.loads(s.to_json()) == s.to_dict()


def test_generate_is_the_cli_output(cli, swarm):
    s, path = swarm
    assert s.text.encode() == cli("generate", "--drones", 12, "--seers", 2, "--seed", 7)
    assert path.read_bytes() == s.text.encode()
    assert len(s) == 12 and len(s.seers) == 2
    lattice = fp.generate(8, 1, graph="lattice", undirected=True)
    assert lattice.text.encode() == cli("generate", "--drones", 8, "--seers", 1, "--graph", "lattice", "--undirected")


def test_edits_are_validated_and_copies_are_independent(paper):
    s = paper.copy()
    s.set_w(3, 1.25).set_gains(mu_eta=2.5)
    assert s.w[3] == 1.25 and s.gains == {"mu_eta": 2.5, "mu_theta": 20.0}
    assert paper.w[3] == 0.5 and paper.gains["mu_eta"] == 3.0
    s.set_w({1: -0.1, 2: 0.0})
    assert s.w == {1: -0.1, 2: 0.0, 3: 1.25, 4: 0.5}
    with pytest.raises(fp.ScenarioError) as e:
        s.set_gains(mu_theta=-20)
    assert e.value.path == "gains.mu_theta"
    assert s.gains["mu_theta"] == 20.0  # unchanged
    with pytest.raises(fp.ScenarioError):
        s.set_w(9, 1.0)


def test_save_writes_the_text(paper, tmp_path):
    path = tmp_path / "p.json"
    paper.save(path)
    assert fp.Scenario.load(path) == paper
    assert path.read_text() == paper.text
