"""undulab.optimize against `undulab optimize --json`: the same document (bytes of the C
side, dict of the Python side), exit-1 outcomes as results, the same result at any thread
count, bad input with the program's exit code and message. Small problems (base_viscous
with run.end = 1 s, a few starts and evaluations) keep every test short."""
import json
import threading
import time

import pytest

import undulab
from undulab import _undulab

FAST = ["--set", "run.end=1"]
K = ["--vary", "body.stiffness=0.5:4:log"]
SMALL = ["--starts", "3", "--max-evals", "30"]


def program(cli, *args):
    """(exit code, parsed stdout) of `undulab optimize ARGS --json --quiet`."""
    p = cli("optimize", *args, "--json", "--quiet")
    assert p.returncode in (0, 1), p.stderr
    return p.returncode, p.stdout


def test_minimize_same_document(cli):
    code, out = program(cli, "base_viscous", *FAST, *K, "--minimize", "cot", *SMALL)
    assert code == 0
    # the C side gives the program's bytes ...
    text = _undulab.optimize(["base_viscous"], ["run.end=1"], ["body.stiffness=0.5:4:log"], "cot",
                             None, [], [], [], ["--starts", "3", "--max-evals", "30"], "native", None)
    assert text == out
    # ... and the function their dict, keys in the same order
    got = undulab.optimize("base_viscous", vary={"body.stiffness": (0.5, 4, "log")},
                           minimize="cot", overrides={"run.end": 1}, starts=3, max_evals=30)
    want = json.loads(out)
    assert got == want and list(got) == list(want)
    assert list(got["metrics"]) == list(undulab.run("base_viscous", overrides={"run.end": 1}))
    assert got["goal"] == "minimize" and got["metric"] == "cot" and got["starts"] == 3


def test_maximize_options_and_history(cli, tmp_path):
    h1, h2 = tmp_path / "cli.csv", tmp_path / "py.csv"
    code, out = program(cli, "base_viscous", *FAST, *K, "--vary", "body.damping=0:0.5",
                        "--maximize", "speed", "--starts", "2", "--max-evals", "24", "--seed", "7",
                        "--xtol", "1e-3", "--from", "body.stiffness=1", "--history", str(h1))
    assert code == 0
    got = undulab.optimize("base_viscous", vary=["body.stiffness=0.5:4:log", "body.damping=0:0.5"],
                           maximize="speed", overrides=["run.end=1"], starts=2, max_evals=24,
                           seed=7, xtol=1e-3, x0={"body.stiffness": 1}, history=h2)
    assert got == json.loads(out)
    assert got["seed"] == 7 and got["local"][0]["x0"]["body.stiffness"] == 1
    assert h1.read_bytes() == h2.read_bytes()


def test_target_missed_is_a_result(cli):
    code, out = program(cli, "base_viscous", *FAST, *K, "--target", "speed=100", *SMALL)
    assert code == 1  # the program's exit code 1 ...
    got = undulab.optimize("base_viscous", vary={"body.stiffness": "0.5:4:log"},
                           target={"speed": 100}, overrides={"run.end": 1}, starts=3, max_evals=30)
    assert got == json.loads(out)  # ... is no exception here
    assert got["goal"] == "target" and not got["misfits"][0]["met"]


def test_target_met_with_tolerance(cli):
    code, out = program(cli, "base_viscous", *FAST, *K, "--target", "speed=0.04",
                        "--target-tol", "0.05", *SMALL)
    got = undulab.optimize("base_viscous", vary={"body.stiffness": (0.5, 4, "log")},
                           target="speed=0.04", target_tol=0.05, overrides={"run.end": 1},
                           starts=3, max_evals=30)
    assert got == json.loads(out)
    assert got["target_tol"] == 0.05
    assert all(m["met"] for m in got["misfits"]) == (code == 0)


def test_constraint(cli):
    for bound, want_code in (("0.03", 0), ("100", 1)):
        code, out = program(cli, "base_viscous", *FAST, *K, "--minimize", "cot",
                            "--constraint", "speed>=" + bound, *SMALL)
        assert code == want_code
        got = undulab.optimize("base_viscous", vary={"body.stiffness": (0.5, 4, "log")},
                               minimize="cot", constraint="speed>=" + bound,
                               overrides={"run.end": 1}, starts=3, max_evals=30)
        assert got == json.loads(out)
        assert got["algorithm"] == "LN_COBYLA"
        assert got["feasible"] == (want_code == 0) == got["constraints"][0]["met"]


def test_several_scenes(cli):
    code, out = program(cli, "base_viscous", "base_dry", *FAST, "--vary", "body.stiffness=0.5:4",
                        "--target", "speed=0.05", "--constraint", "cot<=100", "--starts", "2",
                        "--max-evals", "24")
    got = undulab.optimize(["base_viscous", "base_dry"], vary={"body.stiffness": (0.5, 4)},
                           target={"speed": 0.05}, constraint=["cot<=100"],
                           overrides={"run.end": 1}, starts=2, max_evals=24)
    assert got == json.loads(out)
    assert len(got["metrics"]) == 2 and len(got["misfits"]) == 2 and len(got["constraints"]) == 2


def test_threads_do_not_change_the_result():
    kw = dict(vary={"body.stiffness": (0.5, 4, "log")}, minimize="cot",
              overrides={"run.end": 1}, starts=4, max_evals=32)
    one = undulab.optimize("base_viscous", threads=1, **kw)
    two = undulab.optimize("base_viscous", threads=2, **kw)
    assert one == two
    text = [_undulab.optimize(["base_viscous"], ["run.end=1"], ["body.stiffness=0.5:4:log"], "cot",
                              None, [], [], [], ["--starts", "4", "--max-evals", "32",
                                                 "--threads", str(n)], "native", None)
            for n in (1, 2)]
    assert text[0] == text[1]


def test_gil_released():
    box = {}
    done = threading.Event()

    def work():
        box["t0"] = time.monotonic()
        box["r"] = undulab.optimize("base_viscous", vary={"body.stiffness": (0.5, 4)},
                                    minimize="cot", overrides={"run.end": 4}, starts=2,
                                    max_evals=24, threads=1)
        box["t1"] = time.monotonic()
        done.set()

    th = threading.Thread(target=work)
    ticks = []
    th.start()
    while not done.is_set():
        ticks.append(time.monotonic())  # pure Python: needs the GIL
    th.join()
    t0, t1 = box["t0"], box["t1"]
    assert t1 - t0 > 0.05, "the search was too short to tell"
    inside = [t for t in ticks if t0 + 0.2 * (t1 - t0) < t < t1 - 0.2 * (t1 - t0)]
    assert len(inside) > 100, "%d ticks while the search took %.3f s" % (len(inside), t1 - t0)


# ---- bad input: the program's exit code and message ------------------------------------------

def same(cli, cli_args, call):
    code, msg, out = cli.message("optimize", *cli_args, "--json", "--quiet")
    assert code in (2, 3) and out == ""
    with pytest.raises(undulab.Error) as e:
        call()
    assert str(e.value) == msg
    assert e.value.exit_code == code
    assert isinstance(e.value, undulab.InputError) == (code == 2)


M = {"body.mass": (0.1, 1)}


@pytest.mark.parametrize("args,kw", [
    (["--vary", "body.mass=1:0.5", "--minimize", "cot"], dict(vary={"body.mass": (1, 0.5)}, minimize="cot")),
    (["--vary", "body.mass=0:1:log", "--minimize", "cot"], dict(vary={"body.mass": (0, 1, "log")}, minimize="cot")),
    (["--vary", "body.mass=0.1:1:cube", "--minimize", "cot"], dict(vary=["body.mass=0.1:1:cube"], minimize="cot")),
    (["--vary", "body.lenght=0.1:1", "--minimize", "cot"], dict(vary={"body.lenght": (0.1, 1)}, minimize="cot")),
    (["--vary", "body.links=2:10", "--minimize", "cot"], dict(vary={"body.links": (2, 10)}, minimize="cot")),
    (["--vary", "body.mass=0.1:1", "--set", "body.mass=2", "--minimize", "cot"],
     dict(vary=M, overrides={"body.mass": 2}, minimize="cot")),
    (["--vary", "body.mass=0.1:1", "--minimize", "spede"], dict(vary=M, minimize="spede")),
    (["--vary", "body.mass=0.1:1", "--maximize", "mode"], dict(vary=M, maximize="mode")),
    (["--vary", "body.mass=0.1:1", "--target", "speed=0"], dict(vary=M, target={"speed": 0})),
    (["--vary", "body.mass=0.1:1", "--target", "speed"], dict(vary=M, target={"speed": None})),
    (["--vary", "body.mass=0.1:1", "--minimize", "cot", "--constraint", "speed>0.5"],
     dict(vary=M, minimize="cot", constraint="speed>0.5")),
    (["--vary", "body.mass=0.1:1"], dict(vary=M)),
    (["--vary", "body.mass=0.1:1", "--minimize", "cot", "--maximize", "speed"],
     dict(vary=M, minimize="cot", maximize="speed")),
    (["--minimize", "cot"], dict(vary=None, minimize="cot")),
    (["--vary", "body.mass=0.1:1", "--minimize", "cot", "--starts", "0"], dict(vary=M, minimize="cot", starts=0)),
    (["--vary", "body.mass=0.1:1", "--minimize", "cot", "--threads", "2000"],
     dict(vary=M, minimize="cot", threads=2000)),
    (["--vary", "body.mass=0.1:1", "--minimize", "cot", "--starts", "2", "--max-evals", "4"],
     dict(vary=M, minimize="cot", starts=2, max_evals=4)),
    (["--vary", "body.mass=0.1:1", "--minimize", "cot", "--xtol", "2"], dict(vary=M, minimize="cot", xtol=2)),
    (["--vary", "body.mass=0.1:1", "--minimize", "cot", "--seed", "-1"], dict(vary=M, minimize="cot", seed=-1)),
    (["--vary", "body.mass=0.1:1", "--target", "speed=1", "--target-tol", "0"],
     dict(vary=M, target="speed=1", target_tol=0)),
    (["--vary", "body.mass=0.1:1", "--minimize", "cot", "--from", "body.mass=5"],
     dict(vary=M, minimize="cot", x0={"body.mass": 5})),
    (["--vary", "body.mass=0.1:1", "--minimize", "cot", "--from", "body.length=1"],
     dict(vary=M, minimize="cot", x0=["body.length=1"])),
    (["--vary", "body.mass=0.1:1", "--minimize", "cot", "--engine", "nosuch"],
     dict(vary=M, minimize="cot", engine="nosuch")),
    (["no/such.ini", "--vary", "body.mass=0.1:1", "--minimize", "cot"],
     dict(scene="no/such.ini", vary=M, minimize="cot")),
    (["--vary", "body.length=0.1:1", "--minimize", "cot", "--set", "body.mass=-1"],
     dict(vary={"body.length": (0.1, 1)}, minimize="cot", overrides=["body.mass=-1"])),
    # every run fails: exit 3
    (["--vary", "body.mass=0.1:1", "--minimize", "cot", "--set", "run.max_steps=5", "--starts", "2"],
     dict(vary=M, minimize="cot", overrides={"run.max_steps": 5}, starts=2)),
])
def test_bad_input(cli, args, kw):
    same(cli, args, lambda: undulab.optimize(**kw))


def test_bad_history_path(cli, tmp_path):
    bad = str(tmp_path / "no" / "such" / "h.csv")
    args = ["base_viscous", *FAST, *K, "--minimize", "cot", "--starts", "1", "--max-evals", "8",
            "--history", bad]
    same(cli, args, lambda: undulab.optimize("base_viscous", vary={"body.stiffness": (0.5, 4, "log")},
                                             minimize="cot", overrides={"run.end": 1}, starts=1,
                                             max_evals=8, history=bad))


def test_argument_types():
    with pytest.raises(TypeError):
        undulab.optimize(vary=M, minimize=3)
    with pytest.raises(TypeError):
        undulab.optimize(vary=M, minimize="cot", starts=True)
    with pytest.raises(TypeError):
        undulab.optimize(vary=M, minimize="cot", constraint=[1])
