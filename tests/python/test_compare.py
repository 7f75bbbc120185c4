"""undulab.compare against `undulab compare --format json`: the same document."""
import json

import pytest

import undulab
from undulab import _undulab


def have_bullet():
    return any(e["name"] == "bullet" and e["available"] for e in undulab.engines())


def test_native_only(cli):
    out = cli("compare", "base_viscous", "--engines", "native", "--no-gates", "--set", "run.end=0.5",
              "--format", "json", "--quiet", check=True).stdout
    assert _undulab.compare(["base_viscous"], ["run.end=0.5"], "native", [], 0) == out
    assert undulab.compare("base_viscous", engines=["native"], overrides={"run.end": 0.5}) == json.loads(out)


@pytest.mark.skipif(not have_bullet(), reason="no Bullet twin")
def test_twin_and_tolerance(cli):
    args = ["compare", "base_dry", "corn_snake", "--engines", "native,bullet:contact",
            "--set", "run.end=0.5", "--tolerance", "speed=1e-9", "--format", "json", "--quiet"]
    p = cli(*args)
    assert p.returncode == 1  # the tight tolerance fails: exit 1 in the program ...
    got = undulab.compare(["base_dry", "corn_snake"], engines=("native", "bullet:contact"),
                          overrides={"run.end": 0.5}, tolerances={"speed": 1e-9})
    assert got == json.loads(p.stdout)  # ... and a result, no exception, in Python
    assert got["failed"] > 0 and len(got["reports"]) == 2


@pytest.mark.skipif(not have_bullet(), reason="no Bullet twin")
def test_dt_study(cli):
    args = ["compare", "base_viscous", "--engines", "native,bullet", "--set", "run.end=0.2",
            "--set", "bullet.dt=2e-4", "--dt-study", "--format", "json", "--quiet"]
    out = cli(*args).stdout
    got = undulab.compare("base_viscous", overrides={"run.end": 0.2, "bullet.dt": 2e-4}, dt_study=True)
    assert got == json.loads(out) and got["reports"][0]["dt_study"]


def test_native_law(cli):
    out = cli("compare", "base_dry", "--engines", "native", "--no-gates", "--set", "run.end=0.5",
              "--native-law", "tanh", "--format", "json", "--quiet", check=True).stdout
    r = undulab.compare("base_dry", engines=["native"], overrides=["run.end=0.5"], native_law="tanh")
    assert r == json.loads(out)
    assert r["reports"][0]["scene_as_run"] != undulab.compare(
        "base_dry", engines=["native"], overrides=["run.end=0.5"])["reports"][0]["scene_as_run"]
    with pytest.raises(undulab.InputError, match="--native-law must be paired, scene, coulomb or tanh"):
        undulab.compare("base_dry", engines=["native"], native_law="exact")


@pytest.mark.skipif(not have_bullet(), reason="no Bullet twin")
def test_two_laws_two_reports(cli):
    args = ["compare", "base_dry", "--engines", "native,bullet,bullet:contact",
            "--set", "run.end=0.2", "--format", "json", "--quiet"]
    out = cli(*args).stdout
    r = undulab.compare("base_dry", engines="native,bullet,bullet:contact", overrides=["run.end=0.2"])
    assert r == json.loads(out) and len(r["reports"]) == 2
