"""undulab.run against `undulab run --json`: the same bytes, the same doubles, the same
keys in the same order; the trajectory against `--trajectory`'s CSV, bit for bit. The
numbers themselves are never compared with constants (the core keeps changing)."""
import csv
import json
import os
import struct

import numpy as np
import pytest

import undulab
from undulab import _undulab

CASES = [
    # (scene, engine, overrides as the CLI's --set texts)
    (None, "native", ["run.end=0.5"]),
    ("base_viscous", "native", ["run.end=1"]),
    ("corn_snake", "native", ["run.end=1", "expect.speed=0.1"]),
    ("base_viscous", "native", ["run.end=0.5", "body.links=4", "body.stiffness=1,2,3"]),
    ("base_viscous", "bullet", ["run.end=0.3"]),
    ("base_dry", "bullet", ["run.end=0.2", "bullet.friction=contact"]),
]


def cli_args(scene, engine, sets):
    args = ["run", "--json", "--quiet", "--engine", engine]
    for s in sets:
        args += ["--set", s]
    if scene:
        args.append(scene)
    return args


def bits(x):
    """A JSON value with every float replaced by its 64 bits (so -0.0 != 0.0, NaN == NaN)."""
    if isinstance(x, float):
        return ("f", struct.pack("<d", x))
    if isinstance(x, dict):
        return [(k, bits(v)) for k, v in x.items()]
    if isinstance(x, list):
        return [bits(v) for v in x]
    return x


def available(engine):
    return any(e["name"] == engine and e["available"] for e in undulab.engines())


@pytest.mark.parametrize("scene,engine,sets", CASES)
def test_same_bytes_and_values(cli, scene, engine, sets):
    if not available(engine):
        pytest.skip("engine %s not available" % engine)
    out = cli(*cli_args(scene, engine, sets), check=True).stdout
    # the C side writes exactly what the program prints ...
    text, _ = _undulab.run(scene, engine, sets, False)
    assert text == out
    # ... and run() is that text parsed: same keys, same order, same doubles
    r = undulab.run(scene, engine=engine, overrides=sets)
    ref = json.loads(out)
    assert list(r) == list(ref)
    assert bits(r) == bits(ref)


def test_overrides_mapping_equals_strings(cli):
    a = undulab.run("base_viscous", overrides={"run.end": 0.5, "body.links": 4,
                                               "body.stiffness": [1, 2.5, 3]})
    b = cli.json("run", "base_viscous", "--json", "--set", "run.end=0.5", "--set", "body.links=4",
                 "--set", "body.stiffness=1,2.5,3")
    assert bits(a) == bits(b)
    # a float is passed as the shortest text that reads back to it
    x = 0.1 + 0.2
    c = undulab.run("base_viscous", overrides={"run.end": 0.5, "body.length": x})
    d = cli.json("run", "base_viscous", "--json", "--set", "run.end=0.5", "--set", "body.length=%r" % x)
    assert bits(c) == bits(d)


def test_default_is_the_programs_default(cli):
    """The issue's check: undulab.run()['speed'] is the number `undulab run --json` prints."""
    assert struct.pack("<d", undulab.run()["speed"]) == \
        struct.pack("<d", cli.json("run", "--json", "--quiet")["speed"])


def test_scene_by_name_and_path(cli, scenes):
    by_name = undulab.run("corn_snake", overrides={"run.end": 0.5})
    by_path = undulab.run(os.path.join(scenes, "corn_snake.ini"), overrides={"run.end": 0.5})
    assert by_name["speed"] == by_path["speed"]
    assert by_name == cli.json("run", "corn_snake", "--json", "--set", "run.end=0.5")
    assert by_name["scene"].endswith("corn_snake.ini")
    assert "corn_snake" in undulab.scenes()


def test_trajectory_is_the_csv(cli, tmp_path):
    path = tmp_path / "t.csv"
    for scene, sets in [("base_viscous", ["run.end=1", "body.links=4"]), (None, ["run.end=0.3"])]:
        args = ["run", "--quiet", "--trajectory", str(path)] + [a for s in sets for a in ("--set", s)]
        if scene:
            args.append(scene)
        out = cli(*args, "--json", check=True).stdout
        with open(path) as f:
            rows = list(csv.reader(f))
        header, body = rows[0], rows[1:]
        r = undulab.run(scene, overrides=sets, trajectory=True)
        t = r.pop("trajectory")
        assert list(t) == header
        for c, name in enumerate(header):
            col = np.array([float(row[c]) for row in body])
            assert t[name].dtype == np.float64 and t[name].shape == (len(body),)
            assert np.array_equal(t[name].view(np.uint64), col.view(np.uint64)), name
        # and the rest of the result is the JSON of the same run (a run that samples a
        # trajectory is not bit for bit a run that does not: the sample times cut steps)
        assert bits(r) == bits(json.loads(out))


def test_errors_carry_the_programs_message(cli):
    code, msg, out = cli.message("run", "--engine", "warp")
    with pytest.raises(undulab.InputError) as e:
        undulab.run(engine="warp")
    assert (e.value.exit_code, str(e.value)) == (code, msg) and code == 2 and out == ""
    assert isinstance(e.value, ValueError) and isinstance(e.value, undulab.Error)


def test_numeric_failure(cli, scenes):
    path = os.path.join(scenes, "base_viscous.ini")
    code, msg, _ = cli.message("run", path, "--set", "run.max_steps=10")
    with pytest.raises(undulab.RunError) as e:
        undulab.run(path, overrides={"run.max_steps": 10})
    assert (e.value.exit_code, str(e.value)) == (code, msg) and code == 3
    assert not isinstance(e.value, ValueError)


def test_bad_arguments_are_type_errors():
    with pytest.raises(TypeError):
        undulab.run(overrides={"run.end": True})
    with pytest.raises(TypeError):
        undulab.run(overrides=[1, 2])
    with pytest.raises(TypeError):
        undulab.run(engine=3)


def test_lean_import():
    """import undulab and a native run load no heavy library (as tests/engine/lean_start.sh
    for the program): Bullet only when the twin runs."""
    import re
    import subprocess
    import sys
    heavy = re.compile(r"libBullet|libLinearMath|libOSMesa|libLLVM|libgallium|libav(codec|format|util)|"
                       r"libswscale|libplplot|libcairo|libmpi|libopen-pal|libul_(bullet|render|figure|mpi)")
    prog = "import undulab; undulab.run(overrides={'run.end': 0.01}); undulab.sweep(vary=['body.length=0.3'], " \
           "overrides=['run.end=0.01'])"
    p = subprocess.run([sys.executable, "-c", prog], capture_output=True, text=True,
                       env=dict(os.environ, LD_DEBUG="libs"), check=True)
    loaded = [l.split("calling init: ")[1] for l in p.stderr.splitlines() if "calling init: " in l]
    assert any("libul_core" in l for l in loaded)
    bad = [l for l in loaded if heavy.search(l)]
    assert not bad, bad
