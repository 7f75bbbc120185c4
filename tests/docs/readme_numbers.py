#!/usr/bin/python3
"""The numbers README.md, scenes/README.md and renders/README.md print, checked against
what the program prints (issue 17), and regenerated in one command.

    /usr/bin/python3 tests/docs/readme_numbers.py --undulab build/undulab [--groups G,...]
        checks every claim of the groups (default: the fast ones) and lists the drifts:
        exit 0 all hold, 1 a drift (each listed: file:line, the documented and the
        program's value, the tolerance), 2 usage or a command failed, or a claim's place
        in the docs was not found (the docs changed: update the claim below)
    ... --write         writes the program's values into the docs instead (the one command
                        that regenerates them), in the docs' own format; review the diff
    ... --list          lists the claims (group, file:line, command)

Each claim names its place in a document (a table cell: the row's first cell and the
column; or a regular expression around the number), the command whose output gives the
number (`undulab run SCENE --json`, `undulab bench --rtol-study`, ...), and the kind of
number, which sets the tolerance (relative unless said otherwise):

    metric    speeds, powers, COTs, energies, distances: 2e-5 (the runs are converged
              to better than that: see the rtol study)
    residual  energy-balance residuals: 0.1 (two digits printed; the residual sits at the
              integration tolerance, so it moves with any change to the integrator)
    steps     step and event counts: 0.01
    percent   differences printed in %: 0.02 percentage points absolute
A number also holds when it is the program's value rounded to the digits printed (half a
unit of its last digit). Timings (wall times, speed-ups) are not claims. Groups: fast (about 5 s: the default
suite, ctest -L docs) and slow (C. elegans rows, the window and ε studies, the Bullet
twin's agreement table: about 10 min on 2 cores, ctest label slow). Needs only Debian's /usr/bin/python3.
"""
import argparse
import json
import os
import re
import subprocess
import sys

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
TOL = {"metric": 2e-5, "residual": 0.1, "steps": 0.01, "percent": 0.02}

# ---- formats: how the docs print a number (for --write) ---------------------------------


def fmt_sig(n):
    return lambda v: "%.*g" % (n, v)


def fmt_e(n):
    """1.8e-10 / 4.7e-11: n significant digits, two-digit exponent as the docs write it."""
    def f(v):
        m, e = ("%.*e" % (n - 1, v)).split("e")
        return "%se%s%s" % (m, "-" if int(e) < 0 else "", ("%02d" % abs(int(e))))
    return f


def fmt_fixed(n):
    return lambda v: "%.*f" % (n, v)


def fmt_int(v):
    return "%d" % round(v)


def fmt_pct(n):
    """+0.2% / −0.03%: a sign (Unicode minus) and n decimals."""
    def f(v):
        s = "%.*f" % (n, abs(v))
        return ("−" if v < 0 and float(s) != 0 else "+") + s + "%"
    return f


def parse_number(text):
    t = text.strip().replace("−", "-").replace("*", "").rstrip("%")
    return float(t)


# ---- sources: the commands and what they print -------------------------------------------


class Sources:
    def __init__(self, undulab):
        self.u = undulab
        self.cache = {}

    def _call(self, args):
        key = tuple(args)
        if key not in self.cache:
            p = subprocess.run([self.u] + list(args), cwd=ROOT, capture_output=True, text=True)
            if p.returncode not in (0, 1):
                raise RuntimeError("undulab %s exited %d: %s" % (" ".join(args), p.returncode,
                                                                 p.stderr.strip()[-400:]))
            self.cache[key] = p.stdout
        return self.cache[key]

    def run(self, *args):
        """`undulab run ARGS --json` as a dict."""
        return json.loads(self._call(["run"] + list(args) + ["--json", "--quiet"]))

    def twin(self, scene, friction):
        """(native run, Bullet twin run) of a scene as dicts."""
        extra = ["--set", "bullet.friction=%s" % friction] if friction != "applied" else []
        return (self.run(scene), self.run(scene, "--engine", "bullet", *extra))

    def bench_table(self, study):
        """`undulab bench --STUDY-study`: {scene: {first cell: [cells...]}}."""
        out = self._call(["bench", "--%s-study" % study])
        tables, scene = {}, None
        for line in out.splitlines():
            if line and not line.startswith(" "):
                scene = line.split(".ini")[0].split()[0]
                tables[scene] = {}
            elif scene and line.strip():
                cells = re.split(r"\s{2,}", line.strip())
                tables[scene][cells[0]] = cells[1:]
        return tables


# ---- the claims ------------------------------------------------------------------------------


class Claim:
    def __init__(self, group, doc, where, source, get, kind, fmt):
        self.group, self.doc, self.where = group, doc, where
        self.source, self.get, self.kind, self.fmt = source, get, kind, fmt


CLAIMS = []


def cell(group, doc, row, col, source, get, kind, fmt, after=None):
    """The number in column col (0 = the row's first cell) of the table row whose first
    cell is row: the only such row, or with after, the first one below the first line
    that contains after (a table's caption)."""
    CLAIMS.append(Claim(group, doc, ("cell", row, col, after), source, get, kind, fmt))


def text(group, doc, regex, source, get, kind, fmt):
    """The number matched by the regular expression's group 1 (it must match once)."""
    CLAIMS.append(Claim(group, doc, ("text", regex), source, get, kind, fmt))


def run_get(scene_args, key, scale=1.0):
    return (("run",) + tuple(scene_args), lambda j: j[key] * scale)


def rel_pct(key, ref):
    return lambda j: 100.0 * (j[key] - ref) / abs(ref)


R = "README.md"
S = "renders/README.md"

# README "Validation against the paper": the corn snake row
CS = ("scenes/corn_snake.ini",)
cell("fast", R, "corn_snake (3.1)", 1, ("run",) + CS, lambda j: j["speed"], "metric", fmt_sig(4))
cell("fast", R, "corn_snake (3.1)", 3, ("run",) + CS, rel_pct("speed", 0.027), "percent", fmt_pct(2))
cell("fast", R, "corn_snake (3.1)", 4, ("run",) + CS, lambda j: j["power"], "metric", fmt_sig(4))
cell("fast", R, "corn_snake (3.1)", 6, ("run",) + CS, rel_pct("power", 3.17), "percent", fmt_pct(1))
cell("fast", R, "corn_snake (3.1)", 7, ("run",) + CS, lambda j: j["residual"], "residual", fmt_e(2))

# README "Energy balance": the residuals on the default window
text("fast", R, r"closes to the\n?\s*integration tolerance: residual (\S+) \(corn snake\)", ("run",) + CS,
     lambda j: j["residual"], "residual", fmt_e(2))
text("fast", R, r"\(corn snake\), (\S+) \(base viscous\)", ("run", "scenes/base_viscous.ini"),
     lambda j: j["residual"], "residual", fmt_e(2))
text("fast", R, r"\(base viscous\), (\S+)\n?\s*\(base dry\)", ("run", "scenes/base_dry.ini"),
     lambda j: j["residual"], "residual", fmt_e(2))

text("fast", R, r"its residual falls with `run\.rtol` \((\S+) at 1e-5", ("bench", "rtol"),
     lambda t: float(t["corn_snake"]["1e-05"][3]), "residual", fmt_e(2))
text("fast", R, r"at 1e-5, (\S+) at the default\n?\s*1e-8", ("bench", "rtol"),
     lambda t: float(t["corn_snake"]["1e-08"][3]), "residual", fmt_e(2))

# README "Validation": the C. elegans rows (table 1)
for r in "abcdef":
    src = ("run", "scenes/celegans_%s.ini" % r)
    row = "celegans_%s" % r
    cell("slow", R, row, 2, src, lambda j: j["speed"], "metric", fmt_e(4), after="The C. elegans rows (table 1)")
    cell("slow", R, row, 5, src, lambda j: j["energy_per_cycle"], "metric", fmt_e(4),
         after="The C. elegans rows (table 1)")

# README "Convergence studies": the rtol study, every row (`undulab bench --rtol-study`)
RT = {"1e-5": "1e-05", "1e-6": "1e-06", "1e-7": "1e-07", "**1e-8 (default)**": "1e-08"}
for row, key in RT.items():
    for k, scene in enumerate(("base_dry", "base_viscous", "corn_snake")):
        g = (lambda s, kk: lambda t: float(t[s][kk][0]))(scene, key)
        gr = (lambda s, kk: lambda t: float(t[s][kk][3]))(scene, key)
        gs = (lambda s, kk: lambda t: float(t[s][kk][4]))(scene, key)
        cell("fast", R, row, 1 + 3 * k, ("bench", "rtol"), g, "metric", fmt_fixed(9 if scene != "corn_snake" else 10))
        cell("fast", R, row, 2 + 3 * k, ("bench", "rtol"), gr, "residual", fmt_e(2))
        cell("fast", R, row, 3 + 3 * k, ("bench", "rtol"), gs, "steps", fmt_int)

# README "Convergence studies": the ε study (`undulab bench --eps-study`): steps and events
for row, key in (("tanh, ε = 1e-3 m/s", "tanh, eps 1e-03 m/s"),
                 ("tanh, ε = 1e-4 (the old default)", "tanh, eps 1e-04 m/s"),
                 ("tanh, ε = 1e-5", "tanh, eps 1e-05 m/s")):
    for k, scene in enumerate(("base_dry", "corn_snake")):
        for c, (idx, kind, f) in enumerate(((3, "percent", fmt_pct(3)), (4, "percent", fmt_pct(3)),
                                            (5, "percent", fmt_pct(3)), (6, "steps", fmt_int))):
            g = (lambda s, kk, i: lambda t: parse_number(t[s][kk][i]))(scene, key, idx)
            cell("slow", R, row, 1 + 4 * k + c, ("bench", "eps"), g, kind, f)
for k, scene in enumerate(("base_dry", "corn_snake")):
    g = (lambda s: lambda t: float(t[s]["coulomb (exact)"][6]))(scene)
    cell("slow", R, "**coulomb (exact, default)**", 4 + 4 * k, ("bench", "eps"), g, "steps", fmt_int)

# README "Measuring window": the corn snake's window study (`undulab bench --window-study`)
for row, key in (("[0, 5] s", "[0, 5] s"), ("[0, 10] s", "[0, 10] s"), ("[0, 20] s", "[0, 20] s"),
                 ("[0, 40] s", "[0, 40] s")):
    cell("slow", R, row, 1, ("bench", "window"), (lambda kk: lambda t: float(t["corn_snake"][kk][0]))(key),
         "metric", fmt_sig(5), after="gives, for the corn snake")
    cell("slow", R, row, 2, ("bench", "window"), (lambda kk: lambda t: float(t["corn_snake"][kk][1]))(key),
         "metric", fmt_sig(5), after="gives, for the corn snake")
text("slow", R, r"\| periodic steady state \[68, 70\.67\] s \| (\S+) \|", ("bench", "window"),
     lambda t: float(t["corn_snake"]["periodic [68, 70.67] s"][0]), "metric", fmt_sig(5))
text("slow", R, r"\| periodic steady state \[68, 70\.67\] s \| \S+ \| (\S+) \|", ("bench", "window"),
     lambda t: float(t["corn_snake"]["periodic [68, 70.67] s"][1]), "metric", fmt_sig(5))
text("slow", R, r"moves\n?\s*(\S+) m/s over \[0, 2\] s", ("bench", "window"),
     lambda t: float(t["celegans_a"]["[0, 2] s"][0]), "metric", fmt_sig(3))
text("slow", R, r"m/s over \[0, 2\] s, (\S+) over \[0, 20\] s", ("bench", "window"),
     lambda t: float(t["celegans_a"]["[0, 20] s"][0]), "metric", fmt_sig(3))
text("slow", R, r"over \[0, 20\] s and (\S+) in the steady state", ("bench", "window"),
     lambda t: float(next(v for k, v in t["celegans_a"].items() if k.startswith("periodic"))[0]),
     "metric", fmt_sig(3))

# README "Speed": the native rows' steps, f-evaluations and Jacobians (`undulab bench` prints
# the same counts; `undulab run SCENE --json` gives them alone, without the twins)
SPEED = (("base_dry", "dopri5 \\(exact law\\)", ("scenes/base_dry.ini",), "fast"),
         ("base_dry \\(tanh\\)", "rodas4", ("scenes/base_dry.ini", "--set", "environment.friction_law=tanh"), "slow"),
         ("base_viscous", "dop853", ("scenes/base_viscous.ini",), "fast"),
         ("corn_snake", "dopri5 \\(exact law\\)", ("scenes/corn_snake.ini",), "fast"),
         ("corn_snake \\(tanh\\)", "rodas4", ("scenes/corn_snake.ini", "--set", "environment.friction_law=tanh"), "fast"),
         ("celegans_d", "rodas4 \\(`auto`'s trial\\)", ("scenes/celegans_d.ini",), "slow"),
         ("celegans_d \\(inertia off\\)", "rodas4", ("scenes/celegans_d.ini", "--set", "body.inertia=off"), "slow"))
for case, method, args, group in SPEED:
    head = r"\| %s \| native \| %s \| \S+ \| \S+ \| " % (case, method)
    for k, key in enumerate(("steps", "fevals", "jacobians")):
        text(group, R, head + r"\S+ \| " * k + r"(\S+) \|", ("run",) + args,
             (lambda kk: lambda j: j[kk])(key), "steps", fmt_int)

# README "The Bullet twin": its tables (box sample, issue points, shipped scenes) come from
# `build/test_bullet box_sample` / `issue_*` and the committed compare reports
# (compare/REPORT*.md), not from single `undulab run` calls; not covered here.

# renders/README.md: the gallery's corn snake and the reversed body
text("fast", S, r"scenes/corn_snake\.ini` \((\S+) m/s,", ("run",) + CS, lambda j: j["speed"], "metric", fmt_sig(6))
text("fast", S, r"scenes/corn_snake\.ini` \(\S+ m/s, (\S+) W,", ("run",) + CS, lambda j: j["power"], "metric", fmt_sig(6))
text("fast", S, r"scenes/corn_snake\.ini` \(\S+ m/s, \S+ W, (\S+) J/\(kg m\)\)", ("run",) + CS,
     lambda j: j["cot"], "metric", fmt_sig(6))
POLY = ("run", "--set", "body.stiffness=0.5", "--set", "body.damping=1", "--set", "body.mass=1")
text("fast", S, r"reports `distance (\S+) m \(reversed\)`", POLY, lambda j: j["distance"], "metric", fmt_sig(6))
text("fast", S, r"\(reversed\)`, speed (\S+) m/s", POLY, lambda j: j["speed"], "metric", fmt_sig(3))

# scenes/README.md: the ratio example (c_t = 0.02 with ratio 4.1 gives c_n 0.082)
text("fast", "scenes/README.md", r"`c_t = 0\.02`, `c_n` is (\S+) ", ("run", "scenes/celegans_a.ini",
     "--set", "environment.c_t=0.02", "--set", "run.end=0.01"),
     lambda j: float(j["inputs"]["keys"]["environment.c_n"]), "metric", fmt_sig(3))


# ---- finding, checking, writing ----------------------------------------------------------------


def locate(lines, text_all, claim):
    """(line index, start, end) of the number's text in the document."""
    if claim.where[0] == "cell":
        _, row, col, after = claim.where
        first = 0
        if after:
            heads = [i for i, l in enumerate(lines) if after in l]
            if not heads:
                raise LookupError("no line contains '%s'" % after)
            first = heads[0]
        hits = [i for i, l in enumerate(lines) if i >= first and l.lstrip().startswith("| %s |" % row)]
        if not hits or (len(hits) != 1 and not after):
            raise LookupError("%d table rows start with '| %s |'" % (len(hits), row))
        i = hits[0]
        bars = [m.start() for m in re.finditer(r"\|", lines[i])]
        if col + 2 > len(bars):
            raise LookupError("row '%s' has no column %d" % (row, col))
        a, b = bars[col] + 1, bars[col + 1]
        seg = lines[i][a:b]
        m = re.search(r"[−+\-]?\**[0-9][0-9.e+\-−]*%?\**", seg)
        if not m:
            raise LookupError("row '%s' column %d has no number: %r" % (row, col, seg))
        # the number without markdown emphasis
        num = re.search(r"[−+\-]?[0-9][0-9.e+\-−]*%?", m.group(0))
        return i, a + m.start() + num.start(), a + m.start() + num.end()
    rx = re.compile(claim.where[1])
    found = list(rx.finditer(text_all))
    if len(found) != 1:
        raise LookupError("%d matches of /%s/" % (len(found), claim.where[1]))
    m = found[0]
    start, end = m.start(1), m.end(1)
    i = text_all.count("\n", 0, start)
    line_start = text_all.rfind("\n", 0, start) + 1
    return i, start - line_start, end - line_start


def value_of(src, claim):
    s = claim.source
    if s[0] == "run":
        data = src.run(*s[1:])
    elif s[0] == "twin":
        data = src.twin(*s[1:])
    else:
        data = src.bench_table(s[1])
    return claim.get(data)


def half_unit(shown):
    """Half a unit of the last digit printed: 0.5e-5 for 0.02699, 0.05e-10 for 1.8e-10."""
    t = shown.strip().replace("−", "-").rstrip("%")
    m = re.match(r"[+\-]?(\d*)(?:\.(\d*))?(?:e([+\-]?\d+))?$", t)
    if not m:
        return 0.0
    decimals = len(m.group(2) or "")
    exp = int(m.group(3) or 0)
    return 0.5 * 10.0 ** (exp - decimals)


def holds(doc, got, kind, shown):
    rounding = half_unit(shown) * (1 + 1e-9)
    if abs(doc - got) <= rounding:
        return True
    if kind == "percent":
        return abs(doc - got) <= TOL["percent"]
    return abs(doc - got) <= TOL[kind] * max(abs(got), 1e-300)


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--undulab", default=os.path.join(ROOT, "build", "undulab"))
    ap.add_argument("--groups", default="fast", help="fast, slow or fast,slow (all)")
    ap.add_argument("--write", action="store_true", help="write the program's values into the docs")
    ap.add_argument("--list", action="store_true")
    ap.add_argument("--root", default=ROOT, help="the tree whose docs are checked (default: this one)")
    a = ap.parse_args()
    groups = set(a.groups.split(","))
    claims = [c for c in CLAIMS if c.group in groups]
    src = Sources(os.path.abspath(a.undulab))
    docs = {}
    for c in claims:
        if c.doc not in docs:
            with open(os.path.join(a.root, c.doc), encoding="utf-8") as f:
                t = f.read()
            docs[c.doc] = [t, t.split("\n")]
    bad = drift = 0
    edits = {}
    for c in claims:
        t, lines = docs[c.doc]
        try:
            i, s, e = locate(lines, t, c)
        except LookupError as ex:
            print("%s: claim not found: %s" % (c.doc, ex))
            bad += 1
            continue
        where = "%s:%d" % (c.doc, i + 1)
        if a.list:
            print("%-5s %-24s %-8s undulab %s" % (c.group, where, c.kind, " ".join(c.source)))
            continue
        try:
            got = value_of(src, c)
        except (RuntimeError, KeyError, IndexError, ValueError) as ex:
            print("%s: cannot get the value: %s" % (where, ex))
            bad += 1
            continue
        shown = lines[i][s:e]
        doc = parse_number(shown)
        tol = ("%g points" % TOL["percent"]) if c.kind == "percent" else ("%g relative" % TOL[c.kind])
        if not holds(doc, got, c.kind, shown):
            drift += 1
            print("%s: %s %s, the program gives %s (%.6g; %s tolerance %s; undulab %s)"
                  % (where, "was" if a.write else "DRIFT: the docs say", shown, c.fmt(got), got,
                     c.kind, tol, " ".join(c.source)))
            edits.setdefault(c.doc, []).append((i, s, e, c.fmt(got)))
    if a.list:
        return 2 if bad else 0
    if a.write:
        for doc, es in edits.items():
            lines = docs[doc][1]
            for i, s, e, new in sorted(es, key=lambda x: (x[0], -x[1])):
                lines[i] = lines[i][:s] + new + lines[i][e:]
            with open(os.path.join(a.root, doc), "w", encoding="utf-8") as f:
                f.write("\n".join(lines))
            print("wrote %d number(s) into %s" % (len(es), doc))
        return 2 if bad else 0
    n = len(claims)
    print("%d claims checked (%s): %d hold, %d drift, %d not checkable"
          % (n, ",".join(sorted(groups)), n - drift - bad, drift, bad))
    return 2 if bad else (1 if drift else 0)


if __name__ == "__main__":
    sys.exit(main())
