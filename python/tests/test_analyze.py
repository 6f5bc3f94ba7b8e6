import json

import formpursuit as fp


def test_paper_json_and_text(cli, paper):
    r = fp.analyze(paper)
    assert r.to_dict() == json.loads(cli("analyze", "--json", "-"))
    assert r.json.encode() == cli("analyze", "--json", "-")
    assert r.text.encode() == cli("analyze")
    assert set(r.keys()) == set(r.to_dict().keys())
    assert r.to_dict() == fp.analyze().to_dict()  # None: the paper scenario


def test_sampled_and_threads(cli, paper):
    r = fp.analyze(paper, sample_period=0.01, threads=1)
    assert r.to_dict() == json.loads(cli("analyze", "--json", "-", "--sample-period", 0.01))
    assert "sampled" in r.to_dict()


def test_generated_swarm(cli, swarm):
    s, path = swarm
    assert fp.analyze(s).to_dict() == json.loads(cli("analyze", path, "--json", "-"))


def test_edited_scenario_is_the_file_s(cli, paper, tmp_path):
    s = paper.copy().set_w(3, 4.0).set_gains(mu_theta=15)
    path = tmp_path / "edited.json"
    path.write_text(s.to_json())
    assert fp.analyze(s).to_dict() == json.loads(cli("analyze", path, "--json", "-"))


def test_inner_loop_lag_keys(cli, paper, tmp_path):
    s = paper.copy().edit(lambda d: d.update(inner_loop={"tau": 0.05}))
    path = tmp_path / "lag.json"
    path.write_text(s.to_json())
    r = fp.analyze(s).to_dict()
    assert r == json.loads(cli("analyze", path, "--json", "-"))
    lag = r["lag"]["drones"]
    assert [d["tau"] for d in lag] == [0.05] * 4
    assert all(0.05 < d["tau_max"] < 1 for d in lag) and all(d["w_in_W_tau"] for d in lag)
    assert "lag" not in fp.analyze(paper).to_dict()
