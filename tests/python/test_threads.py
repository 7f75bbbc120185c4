"""Runs release the GIL: while one thread is inside undulab.run, another runs Python
code; runs on several threads give the serial results."""
import threading
import time

import undulab

LONG = dict(overrides={"run.end": 60})  # about half a second of native dry friction


def test_gil_released_during_a_run():
    box = {}
    done = threading.Event()

    def work():
        box["t0"] = time.monotonic()
        box["r"] = undulab.run(**LONG)
        box["t1"] = time.monotonic()
        done.set()

    th = threading.Thread(target=work)
    ticks = []
    th.start()
    while not done.is_set():
        ticks.append(time.monotonic())  # pure Python: needs the GIL
    th.join()
    t0, t1 = box["t0"], box["t1"]
    assert t1 - t0 > 0.05, "the run was too short to tell"
    # With the GIL held for the whole call, this thread could not tick inside it.
    inside = [t for t in ticks if t0 + 0.2 * (t1 - t0) < t < t1 - 0.2 * (t1 - t0)]
    assert len(inside) > 100, "%d ticks while the run took %.3f s" % (len(inside), t1 - t0)


def test_parallel_runs_are_the_serial_runs():
    kinds = [("base_viscous", {"run.end": 2}), ("corn_snake", {"run.end": 2}), (None, {"run.end": 1}),
             ("base_viscous", {"run.end": 1, "body.links": 5})]
    serial = [undulab.run(s, overrides=o) for s, o in kinds]
    out = [None] * len(kinds)

    def one(i):
        s, o = kinds[i]
        out[i] = undulab.run(s, overrides=o)

    ths = [threading.Thread(target=one, args=(i,)) for i in range(len(kinds))]
    t = time.monotonic()
    for th in ths:
        th.start()
    for th in ths:
        th.join()
    print("4 runs on 4 threads: %.3f s" % (time.monotonic() - t))
    assert out == serial
