import pytest

import formpursuit as fp
from conftest import ROOT

INVALID = ROOT / "tests" / "data" / "invalid"


def test_classes():
    assert issubclass(fp.ScenarioError, ValueError) and issubclass(fp.UsageError, ValueError)
    for cls in (fp.ScenarioError, fp.UsageError, fp.DesignError, fp.NumericalError):
        assert issubclass(cls, fp.FormpursuitError)
    assert not issubclass(fp.DesignError, ValueError)


@pytest.mark.parametrize("name, path", [
    ("negative-mu-theta.json", "gains.mu_theta"),
    ("edge-unknown-drone.json", "edges[0].to"),
    ("pole-not-hurwitz.json", "design.observer_poles[2]"),
    ("not-json.json", ""),
])
def test_scenario_error_has_the_json_path(cli, name, path):
    with pytest.raises(fp.ScenarioError) as e:
        fp.Scenario.load(INVALID / name)
    assert e.value.path == path
    # the message is the CLI's (exit 3, "error: <message>")
    r = cli("analyze", INVALID / name, check=False)
    assert r.returncode == 3
    assert r.stderr.decode() == f"error: {e.value}\n"


def test_from_json_errors():
    with pytest.raises(fp.ScenarioError) as e:
        fp.Scenario.from_json("{}", source="mine.json")
    assert str(e.value).startswith("mine.json") or e.value.path != ""
    with pytest.raises(ValueError):
        fp.Scenario.from_json("not json")
    with pytest.raises(fp.ScenarioError):
        fp.Scenario.load(ROOT / "no-such-file.json")


def test_design_error(paper):
    # Without the links 1 -> 2 and 4 -> 2, blind drone 2 hears nobody: a second source
    # component, Assumption 1 fails.
    s = paper.copy().edit(lambda d: d.update(edges=[e for e in d["edges"] if e["to"] != 2]))
    with pytest.raises(fp.DesignError, match="Assumption 1"):
        fp.analyze(s)
    with pytest.raises(fp.DesignError):
        fp.simulate(s, t_end=1)


def test_usage_errors(paper):
    with pytest.raises(fp.UsageError, match="method"):
        fp.simulate(paper, method="rk4")
    with pytest.raises(fp.UsageError):
        fp.simulate(paper, dt=0)
    with pytest.raises(fp.UsageError):
        fp.simulate(paper, drones_out=[9])
    with pytest.raises(fp.UsageError):
        fp.montecarlo(paper, 0)
    with pytest.raises(fp.UsageError):
        fp.montecarlo(paper, 10, w_dist="cauchy:0:1")
    with pytest.raises(fp.UsageError):
        fp.sweep(paper, "k_3", 0, 1, 3)
    with pytest.raises(fp.UsageError):
        fp.robust(paper, w_min=1, w_max=0)
    with pytest.raises(fp.UsageError):
        fp.generate(0, 1)
    with pytest.raises(TypeError):
        fp.analyze("paper")
