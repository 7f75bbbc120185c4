"""undulab.sweep against `undulab sweep`: the same CSV bytes, rows as dicts with the
CSV's columns and values; threads change nothing."""
import csv
import io
import struct

import pytest

import undulab
from undulab import _undulab


def cli_csv(cli, scene, sets, vary, engines, threads=None, log=False):
    args = ["sweep", "--quiet", "--engines", engines]
    args += [a for s in sets for a in ("--set", s)] + [a for v in vary for a in ("--vary", v)]
    if threads is not None:
        args += ["--threads", str(threads)]
    if log:
        args.append("--log")
    if scene:
        args.append(scene)
    return cli(*args, check=True).stdout


CASES = [
    (None, ["run.end=0.5"], ["body.length=0.3:0.7:3"], "native"),
    ("base_viscous", ["run.end=0.5"], ["body.length=0.2,0.4", "body.mass=0.1:1:2:log"], "native"),
    ("base_dry", ["run.end=0.3"], ["environment.mu_n+environment.c_n=1,3", "run.max_steps=10,100000"],
     "native"),
    ("base_viscous", ["run.end=0.2"], ["body.length=0.3,0.5"], "native,bullet"),
]


@pytest.mark.parametrize("scene,sets,vary,engines", CASES)
def test_same_csv(cli, scene, sets, vary, engines):
    if "bullet" in engines and not any(e["name"] == "bullet" and e["available"] for e in undulab.engines()):
        pytest.skip("no Bullet twin")
    out = cli_csv(cli, scene, sets, vary, engines)
    header, rows = _undulab.sweep(scene, sets, vary, engines, -1, False)
    assert header + "".join(rows) == out
    got = undulab.sweep(scene, vary=vary, overrides=sets, engines=engines.split(","))
    assert out.startswith("# undulab sweep: undulab ")  # the plan and version first
    ref = list(csv.DictReader(io.StringIO("".join(l for l in out.splitlines(True) if not l.startswith("#")))))
    assert len(got) == len(ref)
    for g, r in zip(got, ref):
        assert list(g) == list(r)
        for k in r:
            v = g[k]
            if isinstance(v, float):
                assert struct.pack("<d", v) == struct.pack("<d", float(r[k])), k
            elif v is None:
                assert r[k] == ""
            else:
                assert str(v) == r[k], k


def test_failed_points_are_rows(cli):
    rows = undulab.sweep("base_viscous", vary={"run.max_steps": [10, 100000]},
                         overrides={"run.end": 0.3})
    assert [r["status"] for r in rows] == ["failed", "ok"]
    assert rows[0]["native.speed"] is None and rows[0]["message"]
    assert isinstance(rows[1]["native.steps"], int) and isinstance(rows[1]["index"], int)


def test_threads_change_nothing():
    kw = dict(vary={"body.length": [0.2, 0.3, 0.4, 0.5]}, overrides={"run.end": 0.5})
    assert undulab.sweep(threads=1, **kw) == undulab.sweep(threads=2, **kw) == undulab.sweep(**kw)


def test_vary_forms():
    a = undulab.sweep(vary={"body.length": "0.3,0.5"}, overrides={"run.end": 0.3})
    b = undulab.sweep(vary=["body.length=0.3,0.5"], overrides={"run.end": 0.3})
    c = undulab.sweep(vary={"body.length": [0.3, 0.5]}, overrides={"run.end": 0.3})
    assert a == b == c
    d = undulab.sweep(vary={"body.stiffness": [[1, 2], [4, 8]]}, overrides={"run.end": 0.3})
    assert [r["body.stiffness"] for r in d] == ["1 2", "4 8"]
