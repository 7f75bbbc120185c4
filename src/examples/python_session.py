"""The README's Python session: a run with its trajectory, a sweep, a plot of both.

    PYTHONPATH=build/python /usr/bin/python3 src/examples/python_session.py [OUT.png]

(with an install: PYTHONPATH=PREFIX/lib/python3.11/dist-packages, or nothing for the
/usr/local prefix). Debian's python3 with python3-numpy and python3-matplotlib.
"""
import sys

import matplotlib

matplotlib.use("Agg")  # no display needed
import matplotlib.pyplot as plt

import undulab

# one run: the corn snake of section 3.1, with its trajectory
r = undulab.run("corn_snake", trajectory=True)
print("corn snake: %.4f m/s, COT %.3f J/(kg m), efficiency %.3f, residual %.1e"
      % (r["speed"], r["cot"], r["efficiency"], r["residual"]))
t = r["trajectory"]
n = r["links"]

# a sweep: cost of transport against body length, dry and viscous (the paper's fig. 4/6)
lengths = "0.1:1:10"
dry = undulab.sweep(vary={"body.length": lengths})
wet = undulab.sweep("base_viscous", vary={"body.length": lengths})
for row in dry[:3]:
    print("L = %.2f m: %.4f m/s, COT %.3f J/(kg m)" % (row["body.length"], row["native.speed"],
                                                        row["native.cot"]))

fig, (a, b) = plt.subplots(1, 2, figsize=(8, 3.2), dpi=80, constrained_layout=True)
a.plot(t["com_x"], t["com_y"], color="#0072B2", lw=1.5, label="centre of mass")
a.plot(t["x%d" % n], t["y%d" % n], color="#E69F00", lw=0.8, label="head $P_N$")
a.set_aspect("equal")
a.set_xlabel("x [m]")
a.set_ylabel("y [m]")
a.set_title("corn snake, %g s" % r["t_end"], fontsize=10)
a.legend(fontsize=8, loc="upper left")
for rows, label, color in [(dry, "dry", "#D55E00"), (wet, "viscous", "#009E73")]:
    ok = [row for row in rows if row["status"] == "ok"]
    b.plot([row["body.length"] for row in ok], [row["native.cot"] for row in ok], "o-",
           ms=3, color=color, label=label)
b.set_yscale("log")
b.set_xlabel("body length L [m]")
b.set_ylabel("COT [J/(kg m)]")
b.set_title("cost of transport, base case", fontsize=10)
b.legend(fontsize=8)
out = sys.argv[1] if len(sys.argv) > 1 else "python_session.png"
fig.savefig(out)
print("wrote", out)
