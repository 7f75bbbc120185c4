#!/usr/bin/python3
"""Regenerates the seed corpora of tests/fuzz/corpus/ (committed; rerun after the shipped
scenes, the bad-input files or the figure presets change, and review the diff).

    /usr/bin/python3 tests/fuzz/make_seeds.py [build/undulab]

The resume seeds are rows of real sweep files made with the given undulab binary (short
runs: run.end = 0.05 s); without it the resume corpus is left as it is.
Seeds are named after their source; generated ones start with "gen_".
"""
import os
import shutil
import struct
import subprocess
import sys
import tempfile
import zlib

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(os.path.dirname(HERE))
CORPUS = os.path.join(HERE, "corpus")


def put(harness, name, data):
    d = os.path.join(CORPUS, harness)
    os.makedirs(d, exist_ok=True)
    if isinstance(data, str):
        data = data.encode()
    with open(os.path.join(d, name), "wb") as f:
        f.write(data)


def copy_dir(harness, src, prefix, ext=".ini"):
    for n in sorted(os.listdir(src)):
        if n.endswith(ext):
            with open(os.path.join(src, n), "rb") as f:
                put(harness, prefix + n, f.read())


def clear(harness, keep_prefix=None):
    d = os.path.join(CORPUS, harness)
    if os.path.isdir(d):
        for n in os.listdir(d):
            if keep_prefix is None or not n.startswith(keep_prefix):
                os.remove(os.path.join(d, n))


# ---- scene: the shipped scenes, the bad-input files, and a few generated ones ---------------
clear("scene")
copy_dir("scene", os.path.join(ROOT, "scenes"), "scenes_")
copy_dir("scene", os.path.join(ROOT, "tests", "data", "bad"), "bad_")
joints = 31
put("scene", "gen_everything.ini", "\n".join([
    "; every key away from its default, lists continued on indented lines",
    "[scene]", "title = Everything; set #1", "",
    "[body]", "links = 32", "length = 0.123456789", "mass = 1e-3",
    "stiffness = " + ",\n    ".join(", ".join("%.17g" % (0.1 + (j + k) / 7.0) for k in range(4))
                                     for j in range(0, 28, 4)) + ", 0.5, 0.6, 0.7",
    "damping = " + " ".join("%.6g" % (1.0 / (j + 3.0)) for j in range(joints)),
    "inertia = on", "",
    "[environment]", "kind = hybrid", "mu_t = 0.1", "mu_n = 0.7", "c_t = 0.3", "c_n = 1.1",
    "gravity = 1.62", "friction_law = tanh", "friction_eps = 3e-5", "",
    "[gait]", "amplitude_deg = 33.3", "frequency = 0.7", "phase_deg = -45", "",
    "[initial]", "theta_deg = " + ", ".join("%g" % (j - 15) for j in range(joints)), "",
    "[run]", "start = 1.5", "end = 7.25", "protocol = periodic", "integrator = dopri5",
    "rtol = 1e-7", "atol = 1e-9", "sample_dt = 0.01", "max_steps = 123456",
    "periodic_tol = 1e-3", "periodic_cycles = 3", "max_cycles = 77", "",
    "[expect]", "speed = -0.1", "cot = 1e-300", "residual = 0", "",
    "[tolerance]", "speed = 0.05", "head_rms = 0.2", "phase_lag = 0.01", "",
    "[bullet]", "dt = 0.0005", "friction = contact", ""]))
put("scene", "gen_inertialess.ini",
    "[body]\ninertia = off\n[environment]\nkind = viscous ; RFT\n[gait]\nomega = 3\n")
put("scene", "gen_named.ini", "#!scenes/base_dry.ini\n[body]\nlinks = 4\nstiffness = 1 2 3\n")
put("scene", "gen_bom_crlf.ini", b"\xef\xbb\xbf[run]\r\nend = 2\r\nprotocol = window\r\n")
put("scene", "gen_empty.ini", "")

# ---- set: byte 0 = base scene (0 default, 1 base_viscous, 2 corn_snake, 3 celegans_a) -----
clear("set")
sets = [
    (0, ["body.links=32", "body.stiffness=" + ",".join("%g" % (0.1 + j / 7.0) for j in range(31)),
         "body.damping=" + " ".join("%g" % (1.0 / (j + 3)) for j in range(31)),
         "initial.theta=" + ", ".join("%g" % (j / 100.0) for j in range(31))]),
    (0, ["scene.title=Everything; set (round-trip test) #1", "body.length=0.123456789",
         "body.mass=1e-3", "environment.kind=hybrid", "environment.mu_t=0.1",
         "environment.mu_n=0.7", "environment.c_t=0.3", "environment.c_n=1.1",
         "environment.gravity=1.62", "environment.friction_law=tanh",
         "environment.friction_eps=3e-5", "gait.amplitude_deg=33.3", "gait.frequency=0.7",
         "gait.phase_deg=-45", "run.start=1.5", "run.end=7.25", "run.protocol=periodic",
         "run.integrator=dopri5", "run.rtol=1e-7", "run.atol=1e-9", "run.sample_dt=0.01",
         "run.max_steps=123456", "run.periodic_tol=1e-3", "run.periodic_cycles=3",
         "run.max_cycles=77", "expect.speed=-0.1", "expect.cot=1e-300", "expect.residual=0",
         "tolerance.speed=0.05", "tolerance.head_rms=0.2", "bullet.dt=0.0005",
         "bullet.friction=contact"]),
    (1, ["body.inertia=off", "gait.omega=3", "expect.speed=0.05"]),
    (2, [" body.mass = 2 ", "body.damping=0.1, 0.2", "gait.amplitude=0.5"]),
    (3, ["gait.amplitude_deg=20", "gait.frequency=2", "tolerance.path_rms=0.02"]),
    (0, ["body.links=4", "body.stiffness=1 2 3", "run.end=0.25"]),
    (0, ["body.lenght=1"]), (0, ["body.length"]), (0, ["body.length=-1"]),
    (0, ["body.links=abc"]), (0, ["body.stiffness=1,2"]), (0, ["body.wings=2"]),
    (0, ["nosuch.x=1"]), (0, ["gait.omega=nan"]), (0, ["run.start=2", "run.end=1"]),
    (0, ["gait.amplitude=0.5", "gait.amplitude_deg=30"]), (0, ["expect.speed=1", "expect.speed=2"]),
    (2, ["environment.kind=viscous", "bullet.friction=contact"]),
]
for i, (base, lines) in enumerate(sets):
    put("set", "gen_%02d" % i, bytes([base]) + "\n".join(lines).encode() + b"\n")

# ---- vary: byte 0 bit 0 = --log; one spec per line ----------------------------------------
clear("vary")
varies = [
    (0, ["body.length=0.05:1:40"]), (0, ["body.mass=0.1:12:3:log"]),
    (1, ["gait.omega=1:100:3", "environment.c_t=1:3:3:lin"]),
    (0, ["body.stiffness=1 2,4 8"]), (0, ["environment.mu_n+environment.c_n=0.7,3"]),
    (0, ["body.mass+body.length=1,2", "environment.kind=dry,viscous,hybrid"]),
    (0, ["run.max_steps=3,50000000", "--engines=native"]),
    (0, ["--engines=native,bullet", "body.damping=0,0.5"]),
    (0, ["body.length=0:2:3:log"]), (0, ["body.length=1,,2"]), (0, ["body.length=1:2"]),
    (0, ["body.length=1:2:0"]), (0, ["body.lenght=1,2"]), (0, ["body.length=-1,0.5"]),
    (0, ["body.length=1,2", "body.length=3,4"]),
    (0, ["gait.amplitude_deg=10,20,30,40", "gait.omega=1.5707963267948966,3.1415926535897931,"
         "12.566370614359172,25.132741228718345"]),
]
for n in sorted(os.listdir(os.path.join(ROOT, "scenes", "figures"))):
    if not n.endswith(".ini"):
        continue
    legend, xs = [], []
    for line in open(os.path.join(ROOT, "scenes", "figures", n)):
        k, _, v = line.partition("=")
        if k.strip() in ("vary", "x"):
            (legend if k.strip() == "vary" else xs).append(v.split(" ;")[0].strip())
    for x in sorted(set(xs)):  # one plan per panel, as `undulab figure` makes them
        varies.append((0, legend + [x]))
for i, (flags, lines) in enumerate(varies):
    put("vary", "gen_%02d" % i, bytes([flags]) + "\n".join(lines).encode() + b"\n")

# ---- tolerance ----------------------------------------------------------------------------
clear("tolerance")
for i, t in enumerate(["speed=0.01", "cot=1e-3", "head_rms=0.2", "path_rms=0.02",
                       "amplitude=0.05", "phase_lag=0.01", "power=5e-5", "efficiency=1",
                       "speed=0", "speed=-1", "speed=abc", "speed=nan", "nosuch=0.1", "=0.1",
                       "speed", "speed=1e400"]):
    put("tolerance", "gen_%02d" % i, t)

# ---- figure: the presets ------------------------------------------------------------------
clear("figure")
copy_dir("figure", os.path.join(ROOT, "scenes", "figures"), "figures_")
put("figure", "gen_scene.ini", "\n".join([
    "[figure]", "study = s", "scene = base_viscous.ini", "set = run.end=2 ; short",
    "metric = speed", "yscale = 100",
    "[legend]", "vary = environment.mu_n+environment.c_n=0.7,3", "names = a,b",
    "[panel]", "x = body.length=0.1:1:5:log", "yrange = 0:1", ""]))


# ---- png: small images of every colour type, made here --------------------------------------
def png(width, height, color_type, bit_depth, rows, extra=b"", interlace=0):
    def chunk(t, d):
        return struct.pack(">I", len(d)) + t + d + struct.pack(">I", zlib.crc32(t + d) & 0xFFFFFFFF)
    ihdr = struct.pack(">IIBBBBB", width, height, bit_depth, color_type, 0, 0, interlace)
    raw = b"".join(b"\x00" + r for r in rows)
    return (b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", ihdr) + extra +
            chunk(b"IDAT", zlib.compress(raw)) + chunk(b"IEND", b""))


clear("png")
put("png", "gen_gray8_1x1.png", png(1, 1, 0, 8, [b"\x80"]))
put("png", "gen_gray1_3x3.png", png(3, 3, 0, 1, [b"\xa0", b"\x40", b"\xe0"]))
put("png", "gen_rgb8_4x2.png", png(4, 2, 2, 8, [bytes(range(12)), bytes(range(12, 24))]))
put("png", "gen_rgba16_2x2.png", png(2, 2, 6, 16, [bytes(16), bytes(range(16))]))
put("png", "gen_graya8_2x1.png", png(2, 1, 4, 8, [b"\x10\xff\x20\x00"]))
plte = struct.pack(">I", 6) + b"PLTE" + b"\xff\x00\x00\x00\xff\x00"
plte += struct.pack(">I", zlib.crc32(b"PLTE\xff\x00\x00\x00\xff\x00") & 0xFFFFFFFF)
trns = struct.pack(">I", 1) + b"tRNS" + b"\x80" + struct.pack(">I", zlib.crc32(b"tRNS\x80") & 0xFFFFFFFF)
put("png", "gen_palette_3x1.png", png(3, 1, 3, 8, [b"\x00\x01\x00"], extra=plte + trns))
# 1x1 interlaced: Adam7 of a single pixel is one pass with one row
put("png", "gen_interlaced_1x1.png", png(1, 1, 2, 8, [b"\x01\x02\x03"], interlace=1))

# ---- resume: rows of real sweep files of the harness' four plans ----------------------------
PLANS = [
    [],
    ["body.length=0.3,0.5,0.7"],
    ["body.mass=0.1:1:5", "environment.kind=dry,viscous"],
    ["environment.mu_n+environment.c_n=1,3", "gait.amplitude_deg=10:40:4:lin"],
]
undulab = sys.argv[1] if len(sys.argv) > 1 else None
if undulab:
    clear("resume")
    tmp = tempfile.mkdtemp()
    try:
        for p, axes in enumerate(PLANS):
            out = os.path.join(tmp, "p%d.csv" % p)
            cmd = [undulab, "sweep", "--quiet", "--threads", "2", "--set", "run.end=0.05",
                   "--out", out]
            for a in axes:
                cmd += ["--vary", a]
            if not axes:
                cmd += ["--vary", "body.length=0.5"]  # a sweep needs an axis: see below
            if p == 3:
                cmd += ["--engines", "native,bullet"]
            subprocess.run(cmd, check=True)
            with open(out, "rb") as f:
                text = f.read()
            header, _, rows = text.partition(b"\n")
            if not axes:
                # the no-axis plan: drop the axis column from the rows
                rows = b"\n".join(b",".join([r.split(b",")[0]] + r.split(b",")[2:])
                                  for r in rows.split(b"\n") if r) + b"\n"
                header = b",".join([header.split(b",")[0]] + header.split(b",")[2:])
            put("resume", "gen_plan%d_rows" % p, bytes([p]) + rows)
            lines = rows.split(b"\n")
            put("resume", "gen_plan%d_torn" % p, bytes([p]) + b"\n".join(lines[:-2]) +
                b"\n" + lines[-2][: len(lines[-2]) // 2])
            put("resume", "gen_plan%d_raw" % p, bytes([0x80 | p]) + header + b"\n" + rows)
            put("resume", "gen_plan%d_shuffled" % p, bytes([p]) + b"\n".join(reversed(lines[:-1])) + b"\n")
            # a failed point: empty metrics and a quoted message with quotes and commas
            f = lines[0].split(b",")
            nax = len(axes)
            neng = 2 if p == 3 else 1
            failed = f[: 1 + nax] + [b"failed"] + ([b"failed"] + [b""] * 18) * neng
            failed.append(b'"scene: --set: body.length = ""x"", y: not a number"')
            put("resume", "gen_plan%d_failed" % p, bytes([p]) + b",".join(failed) + b"\n" + rows)
    finally:
        shutil.rmtree(tmp)
# ---- dictionaries (libFuzzer -dict): the words of each syntax, from the sources --------------
import re

scene_c = open(os.path.join(ROOT, "src", "scene", "scene.c")).read()
sections = {"S_" + n.upper(): n for n in re.findall(r'"([a-z]+)"', scene_c[
    scene_c.index("kSections[S_COUNT]"):scene_c.index("SECTION_LIST")])}
keys = re.findall(r'\[K_[A-Z_]+\] = \{(S_[A-Z]+), "([a-z_]+)"', scene_c)
metrics = re.findall(r'\{"([a-z_]+)", [01]\}', scene_c)
enums = ["dry", "viscous", "hybrid", "coulomb", "tanh", "on", "off", "window", "periodic",
         "rodas4", "dopri5", "applied", "contact"]
numbers = ["0", "-0", "1e308", "-1e308", "1e-320", "4.9406564584124654e-324",
           "1.7976931348623157e308", "nan", "inf", "0x1p-3", "9223372036854775807", "1e400"]
dict_dir = os.path.join(HERE, "dict")
os.makedirs(dict_dir, exist_ok=True)


def q(t):
    return '"' + "".join(c if 32 <= ord(c) < 127 and c not in '"\\' else "\\x%02x" % ord(c)
                         for c in t) + '"'


def write_dict(name, words):
    with open(os.path.join(dict_dir, name + ".dict"), "w") as f:
        f.write("# libFuzzer dictionary of fuzz_%s (generated by make_seeds.py)\n" % name)
        for w in dict.fromkeys(words):
            f.write(q(w) + "\n")


scene_words = (["[%s]" % n for n in sections.values()] + [k for _, k in keys] + metrics + enums +
               numbers + [" = ", " ; ", "\n    ", "\r\n", "\xef\xbb\xbf", "#!", ", "])
write_dict("scene", scene_words)
set_words = (["%s.%s=" % (sections[s_], k) for s_, k in keys] + ["expect.%s=" % m for m in metrics] +
             ["tolerance.%s=" % m for m in metrics] + enums + numbers + ["\n", ", ", " "])
write_dict("set", set_words)
write_dict("vary", ["%s.%s=" % (sections[s_], k) for s_, k in keys] + numbers +
           [":log", ":lin", ":", ",", "+", "--engines=", "native", "bullet", "1000000", "5000"])
write_dict("tolerance", [m + "=" for m in metrics] + numbers)
write_dict("resume", [",ok", ",failed", ",skipped", ",\"\"\n", "\"\"", ",undulation",
                      ",reversed", "\n"] + numbers)
write_dict("figure", ["[figure]", "[legend]", "[panel]", "title = ", "metric = ", "ylabel = ",
                      "yscale = ", "study = ", "scene = ", "set = ", "vary = ", "names = ",
                      "label = ", "x = ", "xlabel = ", "yrange = ", " ;", "base_dry.ini"] +
           ["%s.%s=" % (sections[s_], k) for s_, k in keys] + numbers)
print("corpora written to", CORPUS)
