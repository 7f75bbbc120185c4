"""Every kind of bad input gives the Python module the program's exit code and message:
each file of tests/data/bad/, bad overrides, unknown engines, axes and tolerances, and an
engine whose module is missing."""
import glob
import os
import subprocess
import sys

import pytest

import undulab

BAD = sorted(glob.glob(os.path.join(os.environ.get("UL_TEST_DATA_DIR", "tests/data"), "bad", "*.ini")))


def same(cli, cli_args, call):
    code, msg, out = cli.message(*cli_args)
    assert code in (2, 3) and out == ""
    with pytest.raises(undulab.Error) as e:
        call()
    assert str(e.value) == msg
    assert e.value.exit_code == code
    assert isinstance(e.value, undulab.InputError) == (code == 2)


@pytest.mark.parametrize("path", BAD, ids=[os.path.basename(p) for p in BAD])
def test_bad_scene_file(cli, path):
    same(cli, ["run", path], lambda: undulab.run(path))


@pytest.mark.parametrize("sets", [
    ["body.length=-1"], ["body.lenght=1"], ["nosuch.x=1"], ["body.length"], ["body.links=abc"],
    ["gait.omega=nan"], ["gait.amplitude=0.5", "gait.amplitude_deg=30"],
    ["body.mass=1", "body.mass=2"], ["body.stiffness=1,2", "body.links=4"],
    ["run.start=2", "run.end=1"],
])
def test_bad_override(cli, sets):
    args = ["run"] + [a for s in sets for a in ("--set", s)]
    same(cli, args, lambda: undulab.run(overrides=sets))


def test_scene_not_found(cli):
    same(cli, ["run", "no_such_scene"], lambda: undulab.run("no_such_scene"))
    same(cli, ["run", "/no/such/scene.ini"], lambda: undulab.run("/no/such/scene.ini"))


def test_unknown_engine_variant(cli):
    same(cli, ["run", "--engine", "bullet:contact"], lambda: undulab.run(engine="bullet:contact"))


@pytest.mark.parametrize("vary,engines", [
    (["body.length=1:2"], "native"), (["body.lenght=0.1,0.2"], "native"),
    (["body.length=0.1,0.2", "body.length=0.3"], "native"), (["body.length=0.1,0.2"], "warp"),
    (["body.length=-1:0.5:3:log"], "native"),
])
def test_bad_sweep(cli, vary, engines):
    args = ["sweep", "--engines", engines] + [a for v in vary for a in ("--vary", v)]
    same(cli, args, lambda: undulab.sweep(vary=vary, engines=engines))


def test_bad_sweep_threads(cli):
    same(cli, ["sweep", "--vary", "body.length=0.3", "--threads", "2000"],
         lambda: undulab.sweep(vary=["body.length=0.3"], threads=2000))


@pytest.mark.parametrize("engines,tols", [
    ("native,warp", []), ("native,native", []), ("native,", []), ("native,bullet", ["speed=-1"]),
    ("native,bullet", ["nosuch=0.1"]),
])
def test_bad_compare(cli, engines, tols):
    args = ["compare", "--engines", engines] + [a for t in tols for a in ("--tolerance", t)]
    same(cli, args, lambda: undulab.compare(engines=engines, tolerances=tols))


def test_module_missing(cli, tmp_path):
    """UL_MODULE_PATH pointing nowhere: the twin is not available, exit 3, same message
    (in a fresh interpreter: modules are looked up once per process)."""
    env = {"UL_MODULE_PATH": str(tmp_path)}
    code, msg, _ = cli.message("run", "--engine", "bullet", env=env)
    assert code == 3
    prog = ("import undulab\n"
            "try:\n    undulab.run(engine='bullet')\n"
            "except undulab.RunError as e:\n    print(e.exit_code); print(e)\n")
    p = subprocess.run([sys.executable, "-c", prog], capture_output=True, text=True,
                       env=dict(os.environ, **env), check=True)
    assert p.stdout == "%d\n%s\n" % (code, msg)
