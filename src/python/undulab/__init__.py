"""undulab: reduced models of lateral undulatory locomotion, from Python.

The same runs as the ``undulab`` program, in the same process, through the same C
libraries (libul_*.so.0):

    >>> import undulab
    >>> r = undulab.run("corn_snake")                 # undulab run corn_snake --json
    >>> r["speed"], r["cot"]
    >>> rows = undulab.sweep(vary={"body.length": "0.1:0.9:9"})   # undulab sweep --vary ...
    >>> c = undulab.compare("base_dry", engines=("native", "bullet"))  # undulab compare --format json
    >>> o = undulab.optimize(vary={"body.stiffness": (0.1, 8, "log")}, minimize="cot")

* :func:`run` returns a dict with exactly the keys and values of ``undulab run --json``
  (``trajectory=True`` adds numpy arrays named like the ``--trajectory`` CSV columns);
* :func:`sweep` returns the rows of ``undulab sweep`` as dicts;
* :func:`compare` returns the document of ``undulab compare --format json`` as a dict;
* :func:`optimize` returns the document of ``undulab optimize --json`` as a dict;
* :func:`engines` and :func:`scenes` list what this installation has.

Numbers are bit-identical to the program's: the C side writes the program's JSON and
CSV with the program's own writers (``%.17g``, which reads back to the same double) and
this module parses them. A failure raises :class:`Error` with the message the program
prints for the same input (without its ``undulab CMD:`` prefix): :class:`InputError`
(also a ``ValueError``) for bad input, the program's exit code 2; :class:`RunError`
(also a ``RuntimeError``) for a numeric failure or an engine that is not available,
exit code 3. Every call releases the GIL while the libraries work, so that runs in
several Python threads go in parallel.

Scenes are files or the names of shipped scenes (``scenes()``); their keys, with units,
are documented in the shipped ``scenes/README.md``. ``help(undulab.run)`` lists the
result keys.
"""

import csv as _csv
import numbers as _numbers
import os as _os
import json as _json

from . import _undulab

__all__ = ["run", "sweep", "compare", "optimize", "engines", "scenes", "Error", "InputError",
           "RunError", "__version__"]

#: Version of the undulab headers the module was built against ("0.1.0").
__version__ = _undulab.version


class Error(Exception):
    """An undulab failure: the message the ``undulab`` program prints for the same input
    (after its ``undulab CMD:`` prefix) and the program's exit code (``exit_code``: 2 bad
    input, 3 numeric failure or engine not available)."""

    def __init__(self, message, exit_code=3):
        super().__init__(message)
        self.message = message
        self.exit_code = exit_code


class InputError(Error, ValueError):
    """Bad input: an unknown engine, an unreadable scene, a bad key or value, a bad axis
    (the program's exit code 2; nothing ran)."""


class RunError(Error, RuntimeError):
    """A run failed (non-finite state, runaway energy, step-size underflow, step budget),
    or an engine is not available (not built, or its module missing): exit code 3."""


def _raise(failure):
    code, message = failure.args
    cls = InputError if code == 2 else RunError
    raise cls(message, code) from None


# ---- arguments -----------------------------------------------------------------------------

def _value_text(v, sep=","):
    """A scene value as the program's command line gives it: numbers as the shortest text
    that reads back to the same double, lists comma-separated (per joint)."""
    if isinstance(v, str):
        return v
    if isinstance(v, bool):
        raise TypeError("a scene value cannot be a bool (%r)" % (v,))
    if isinstance(v, _numbers.Integral):
        return str(int(v))
    if isinstance(v, _numbers.Real):
        return repr(float(v))
    if isinstance(v, (list, tuple)) or hasattr(v, "__array__"):
        return sep.join(_value_text(x, " ") for x in v)
    raise TypeError("a scene value must be a str, a number or a list of numbers, not %s"
                    % type(v).__name__)


def _assignments(overrides, what="overrides"):
    """overrides -> ["section.key=value", ...] in order."""
    if overrides is None:
        return []
    if isinstance(overrides, str):
        return [overrides]
    if hasattr(overrides, "items"):
        return ["%s=%s" % (k, _value_text(v)) for k, v in overrides.items()]
    out = []
    for a in overrides:
        if not isinstance(a, str):
            raise TypeError("%s: expected 'section.key=value' strings or a mapping, got %s"
                            % (what, type(a).__name__))
        out.append(a)
    return out


def _vary_specs(vary, join, value_sep):
    """vary (a string, a mapping KEY -> text or values, or 'KEY=SPEC' strings) ->
    ["KEY=SPEC", ...] in order; a mapping's values are joined with join, each value's own
    list (per joint) with value_sep."""
    if vary is None:
        return []
    if isinstance(vary, str):
        return [vary]
    if hasattr(vary, "items"):
        out = []
        for k, v in vary.items():
            if isinstance(v, str):
                out.append("%s=%s" % (k, v))
            else:
                out.append("%s=%s" % (k, join.join(_value_text(x, value_sep) for x in v)))
        return out
    return _assignments(vary, "vary")


def _axes(vary):
    """vary -> ["KEY=SPEC", ...] in order: a sweep's values, comma-separated."""
    return _vary_specs(vary, ",", " ")


def _scene(scene):
    if scene is None:
        return None
    return _os.fspath(scene)


def _engine_list(engines):
    if isinstance(engines, str):
        return engines
    return ",".join(engines)


# ---- run -----------------------------------------------------------------------------------

def run(scene=None, *, engine="native", overrides=None, trajectory=False):
    """Runs one scene with one engine: ``undulab run [SCENE] --json``.

    scene
        a scene file (str or path), or the name of a shipped scene (``"corn_snake"``,
        see :func:`scenes`); None: the built-in default, the paper's base case of figures
        4/6/8 in the dry environment. The program's ``SCENE``.
    engine
        the engine to run, ``--engine NAME``: {engines}.
    overrides
        scene keys to override, each checked like a line of the file, ``--set
        section.key=value``: a mapping ``{{"body.length": 0.3, "body.stiffness": [1, 2]}}``
        (numbers are passed as the shortest text that reads back to the same double, lists
        comma-separated) or a sequence of ``"section.key=value"`` strings; applied in order.
    trajectory
        also return the sampled trajectory (every ``run.sample_dt``), ``--trajectory
        FILE.csv``: ``result["trajectory"]`` is a dict of 1-D numpy float64 arrays, one per
        column of the CSV, with the same names and values:
{columns}.

    Returns a dict with exactly the keys and values of the program's ``--json`` output
    (SI units; the numbers bit-identical to the program's; ``null`` is None), in this
    order:

{keys}
    Raises :class:`InputError` (exit code 2: unknown engine, unreadable scene, bad key or
    value; nothing runs) or :class:`RunError` (exit code 3: numeric failure of the run, or
    the engine is not available), with the program's message. ``--quiet`` has no
    counterpart (nothing is printed); the GIL is released while the scene loads and runs.
    ``--from`` has none either: a saved result's ``json.load(f)["inputs"]`` holds its keys
    (``"keys"``) and the ones that came from ``--set`` (``"set"``).
    """
    try:
        text, traj = _undulab.run(_scene(scene), engine, _assignments(overrides), bool(trajectory))
    except _undulab.Failure as f:
        _raise(f)
    result = _json.loads(text)
    if trajectory:
        import numpy as np
        names, count, data = traj
        table = np.frombuffer(data, dtype=np.float64).reshape(count, len(names))
        result["trajectory"] = {n: table[:, c].copy() for c, n in enumerate(names)}
    return result


# ---- sweep ---------------------------------------------------------------------------------

def _field(name, text):
    """A sweep CSV field -> a Python value."""
    if name == "index" or name.endswith(".steps"):
        return int(text) if text != "" else None
    if name in ("status", "message") or name.endswith(".status") or name.endswith(".mode"):
        return text
    if text == "":
        return None
    try:
        return float(text)
    except ValueError:
        return text  # an axis value that is not a number ("1 2", "dry")


def sweep(scene=None, *, vary, overrides=None, threads=None, engines=("native",), log=False):
    """Runs a grid of scenes: ``undulab sweep [SCENE] --vary KEY=SPEC...``.

    scene
        as for :func:`run` (``SCENE``); the base of every point.
    vary
        the axes of the grid, ``--vary KEY=SPEC`` (the first outermost, the last fastest):
        a mapping ``{{"body.length": "0.1:0.9:9"}}`` whose values are a SPEC text
        (``start:stop:count[:log|:lin]``, ``v1,v2,...``) or a sequence of values
        (``[0.1, 0.2]``; a per-joint value is itself a list, ``[[1, 2], [4, 8]]``); or a
        sequence of ``"KEY=SPEC"`` strings. ``K1+K2`` keys set several keys to the same value.
    overrides
        fixed overrides of the scene, as for :func:`run` (``--set``).
    threads
        worker threads 1..1024, ``--threads N`` (None: every online processor). The rows do
        not depend on it.
    engines
        the engines run at every point, ``--engines LIST``: a sequence of names (or one
        comma-separated str) out of {engines}.
    log
        ranges without ``:lin``/``:log`` are log-spaced, ``--log``.

    Returns one dict per grid point, in grid order, with the columns of the program's
    CSV (same names, same values: numbers as floats, ``index`` and ``E.steps`` as ints,
    statuses, modes and the message as str, an empty field as None): ``index``, one per
    axis (its KEY text), ``status`` (ok/failed), then per engine E: ``E.status``,
{columns};
    last ``message`` (why a point failed). A point that fails is a row with status
    ``"failed"``, as in the program; bad input raises :class:`InputError`. ``--out``,
    ``--resume``, ``--count``, ``--quiet`` and ``--bench-fig4`` belong to the program's
    files and terminal and have no counterpart. The GIL is released while the grid runs.
    """
    if threads is None:
        threads = -1  # every online processor (the program without --threads)
    if isinstance(threads, bool) or not isinstance(threads, _numbers.Integral):
        raise TypeError("threads must be an int or None, not %s" % type(threads).__name__)
    try:
        header, rows = _undulab.sweep(_scene(scene), _assignments(overrides), _axes(vary),
                                      _engine_list(engines), int(threads), bool(log))
    except _undulab.Failure as f:
        _raise(f)
    # the header's last line: the comment lines before it hold the plan and version
    names = next(_csv.reader([header.rstrip("\n").split("\n")[-1]]))
    out = []
    for line in rows:
        fields = next(_csv.reader([line.rstrip("\n")]))
        out.append({n: _field(n, v) for n, v in zip(names, fields)})
    return out


# ---- compare -------------------------------------------------------------------------------

def compare(scene=None, *, engines=("native", "bullet"), overrides=None, tolerances=None,
            dt_study=False, dt_levels=3, native_law="paired"):
    """Runs several engines on the same scene and compares them: ``undulab compare
    [SCENE...] --format json``.

    scene
        as for :func:`run` (``SCENE``), or a sequence of them (``SCENE...``): one report
        per scene.
    engines
        ``--engines LIST``, the reference first: a sequence of engine specs (or one
        comma-separated str) out of {engines}; ``NAME:VALUE`` sets the engine's variant key
        (``bullet:contact``: ``bullet.friction = contact``).
    overrides
        as for :func:`run`, applied to every scene (``--set``).
    tolerances
        relative tolerances that set or override the scenes' ``[tolerance]``,
        ``--tolerance metric=rel``: a mapping ``{{"speed": 0.01}}`` or ``"metric=rel"`` strings.
    dt_study, dt_levels
        also run each fixed-step engine at dt/2, dt/4, ... (``--dt-study``) with
        ``dt_levels`` steps, 3..6 (``--dt-levels N``), and classify each discrepancy.
    native_law
        the reference's friction law on dry ground, ``--native-law L``: ``"paired"``
        (default: the law each engine pairs with, tanh of the same width for applied
        friction, the exact coulomb law for contact; one report per law when the engines
        differ), ``"scene"``, ``"coulomb"`` or ``"tanh"``.

    Returns the document ``undulab compare --format json`` prints, as a dict:
    ``{{"undulab": version, "reports": [one per scene (two when the engines pair
    with different native laws): scene, title, scene_as_run, env,
    links, protocol, sample_dt, window, reference, engines (name, version, precision,
    settings, dt, tracking_error, steps, rejected, metrics), rows (name, kind, unit,
    tolerance_key, tolerance, tolerance_source, tolerance_line, expect, value, abs_diff,
    rel_diff, check), dt_study (engine, dt, steps, rows: value, rel_diff, order,
    extrapolated, rel_extrapolated, verdict), passed, failed], "passed": N, "failed":
    N}}``. A tolerance exceeded is no exception (the program's exit code 1): see
    ``"failed"``. Bad input raises :class:`InputError` (exit code 2), an engine that fails
    or is not available :class:`RunError` (3). ``--format``, ``--report`` and
    ``--quiet`` belong to the program's output and have no counterpart (the result is the
    json format, whose "revision" is the build's source revision); nor has the tests-only
    ``--test-scale-mu-n``. Nor have the gate options
    ``--no-gates`` and ``--min-checks N``: this function returns the report and gates
    nothing (check ``"passed"`` and ``"failed"``, and that they are not both 0). The GIL
    is released while the engines run.
    """
    if scene is None or isinstance(scene, (str, bytes)) or hasattr(scene, "__fspath__"):
        scenes_ = [_scene(scene)]
    else:
        scenes_ = [_scene(s) for s in scene]
    if tolerances is None:
        tols = []
    elif hasattr(tolerances, "items"):
        tols = ["%s=%s" % (k, _value_text(v)) for k, v in tolerances.items()]
    else:
        tols = _assignments(tolerances, "tolerances")
    levels = int(dt_levels) if dt_study else 0
    try:
        text = _undulab.compare(scenes_, _assignments(overrides), _engine_list(engines), tols,
                                levels, str(native_law))
    except _undulab.Failure as f:
        _raise(f)
    return _json.loads(text)


# ---- optimize ------------------------------------------------------------------------------

def _bounds(vary):
    """vary -> ["KEY=LO:HI[:log]", ...] in order."""
    return _vary_specs(vary, ":", ",")


def _targets(target):
    """target -> ["METRIC=VALUE" | "METRIC", ...] in order."""
    if target is None:
        return []
    if isinstance(target, str):
        return [target]
    if hasattr(target, "items"):
        return [k if v is None else "%s=%s" % (k, _value_text(v)) for k, v in target.items()]
    return _assignments(target, "target")


def _texts(values, what):
    """a str or a sequence of str -> a list of str."""
    if values is None:
        return []
    if isinstance(values, str):
        return [values]
    out = []
    for v in values:
        if not isinstance(v, str):
            raise TypeError("%s: expected str, got %s" % (what, type(v).__name__))
        out.append(v)
    return out


def optimize(scene=None, *, vary, minimize=None, maximize=None, target=None, constraint=None,
             starts=None, seed=None, threads=None, max_evals=None, xtol=None, target_tol=None,
             x0=None, history=None, overrides=None, engine="native"):
    """Searches the box of the varied keys for the point that minimises or maximises a
    metric, or fits metrics to targets: ``undulab optimize [SCENE...] --json``.

    scene
        as for :func:`run` (``SCENE``), or a sequence of them (``SCENE...``, at most 16):
        every point runs each scene, the objective is summed over them and a constraint
        must hold in each.
    vary
        the varied scene keys (any key that takes a number), ``--vary KEY=LO:HI[:log]``: a
        mapping ``{{"body.stiffness": (0.1, 8, "log")}}`` whose values are ``(LO, HI)``,
        ``(LO, HI, "log")`` or a ``"LO:HI[:log]"`` text, or a sequence of
        ``"KEY=LO:HI[:log]"`` strings; linear scale by default.
    minimize, maximize
        minimise / maximise this metric, summed over the scenes (``--minimize METRIC``,
        ``--maximize METRIC``). Give exactly one of minimize, maximize and target. METRIC
        is a numeric key of the run JSON:
{metrics}.
    target
        fit: minimise the sum of squared relative misfits ((m - VALUE) / VALUE)^2,
        ``--target METRIC=VALUE``: a mapping ``{{"speed": 0.8}}`` (a value None takes each
        scene's ``[expect]`` METRIC, ``"expect.NAME"`` its [expect] NAME) or a sequence of
        ``"METRIC=VALUE"`` / ``"METRIC"`` strings.
    target_tol
        a target is met within this relative misfit, ``--target-tol REL`` (None: 0.01).
    constraint
        ``--constraint M>=V`` / ``M<=V``: a str or a sequence of them, e.g. ``"speed>=0.5"``.
    starts
        starting points of the local searches, ``--starts N`` (None: 4 + 4 x the number of
        varied keys); 1 = one local search.
    seed
        scrambles the starting points, ``--seed S`` (None: 1).
    threads
        worker threads, one start each, ``--threads N`` (None or 0: every online
        processor). The result does not depend on it.
    max_evals
        the evaluation budget shared evenly by the starts, ``--max-evals N`` (None: 20 x
        (keys + 1) per start).
    xtol
        a local search ends when a step moves every variable by less than this fraction of
        its range, ``--xtol REL`` (None: 1e-4).
    x0
        start 0 begins here instead of at the first sequence point, ``--from KEY=VALUE``:
        a mapping ``{{"body.stiffness": 1.0}}`` or ``"KEY=VALUE"`` strings (keys not given:
        the middle of their range).
    history
        also write every evaluation as CSV to this file, ``--history FILE.csv``.
    overrides
        fixed overrides of every scene, as for :func:`run` (``--set``).
    engine
        the engine of every run, ``--engine NAME``: {engines}.

    Returns the document ``undulab optimize --json`` prints, as a dict with the same keys
    in the same order and the same numbers: ``algorithm``, ``start_points``, ``goal``,
    ``metric`` (minimize/maximize), ``best`` (key -> value), ``objective`` (the metric, or
    the sum of squared misfits), ``feasible``, ``target_tol`` and ``misfits`` (targets: per
    scene and target ``scene``, ``metric``, ``target``, ``value``, ``misfit``, ``met``),
    ``constraints`` (per scene and constraint: ``metric``, ``op``, ``bound``, ``value``,
    ``met``), ``evaluations``, ``starts``, ``converged``, ``failed_runs``, ``seed``,
    ``local`` (per start: ``start``, ``x0``, ``x``, ``objective``, ``status``,
    ``evaluations``, ``failed``, ``stop``), ``metrics`` (the dict of :func:`run` at the
    best point; a list of them with several scenes). A constraint not met or a target
    missed is no exception (the program's exit code 1): see ``feasible`` and ``misfits``.
    Bad input raises :class:`InputError` (exit code 2: unknown metric or key, LO >= HI, a
    log scale with LO <= 0, a bad option value; nothing runs), every run failing or an
    engine that is not available :class:`RunError` (3), with the program's message.
    ``--json`` and ``--quiet`` belong to the program's output and have no counterpart
    (nothing is printed). The GIL is released while the search runs.
    """
    if scene is None:
        scenes_ = []
    elif isinstance(scene, (str, bytes)) or hasattr(scene, "__fspath__"):
        scenes_ = [_scene(scene)]
    else:
        scenes_ = [_scene(s) for s in scene]
    if x0 is None:
        from_ = []
    elif hasattr(x0, "items"):
        from_ = ["%s=%s" % (k, _value_text(v)) for k, v in x0.items()]
    else:
        from_ = _assignments(x0, "x0")
    opts = []
    for opt, v in (("--target-tol", target_tol), ("--starts", starts), ("--seed", seed),
                   ("--threads", threads), ("--max-evals", max_evals), ("--xtol", xtol)):
        if v is not None:
            opts += [opt, _value_text(v)]
    for name, v in (("minimize", minimize), ("maximize", maximize)):
        if v is not None and not isinstance(v, str):
            raise TypeError("%s must be a metric name (str), not %s" % (name, type(v).__name__))
    try:
        text = _undulab.optimize(scenes_, _assignments(overrides), _bounds(vary), minimize,
                                 maximize, _targets(target), _texts(constraint, "constraint"),
                                 from_, opts, str(engine),
                                 None if history is None else _os.fspath(history))
    except _undulab.Failure as f:
        _raise(f)
    return _json.loads(text)


# ---- what this installation has -------------------------------------------------------------

def engines():
    """The engines of the registry, reference first: a list of dicts with ``name``,
    ``label``, ``summary``, ``available`` (its module loads here), ``why`` (the reason it
    is not) and ``variants`` (``"NAME:VALUE"`` specs)."""
    return [dict(name=n, label=l, summary=s, available=a, why=w, variants=v)
            for n, l, s, a, w, v in _undulab.engines()]


def scenes():
    """The names of the shipped scenes (the program's ``undulab run NAME``), sorted; their
    directory is ``scenes.dir``."""
    d, names = _undulab.scenes()
    scenes.dir = d
    return [n for n in names.split(", ") if n]


# ---- the docstrings name what the libraries know ----------------------------------------------

def _wrap(text, indent, width=88):
    """A comma-separated list on lines of at most width columns, breaking after commas."""
    pad = " " * indent
    lines, line = [], pad
    for item in text.split(", "):
        piece = item if line == pad else " " + item
        if len(line) + len(piece) + 1 > width and line != pad:
            lines.append(line)
            line, piece = pad, item
        line += piece + ","
    lines.append(line.rstrip(","))
    return "\n".join(lines)


def _fill_docs():
    reg = _undulab.engines(False)  # (names only: no module is opened at import)
    plain = ", ".join(e[0] for e in reg)
    specs = ", ".join([e[0] for e in reg] + [v for e in reg for v in e[5]])
    keys = "".join("    " + line + "\n" for line in _undulab.run_json_help().splitlines())
    traj = "t, u1, u2, com_x, com_y, theta_1..theta_N, x0, y0 .. xN, yN (joint points), work, " \
           "diss_friction, diss_damping, energy"
    cols = ", ".join("E.%s%s" % (n, " [%s]" % u if u and u != "1" else "")
                     for n, u in _undulab.sweep_columns())
    if run.__doc__:  # (python -OO drops docstrings)
        run.__doc__ = run.__doc__.format(engines=plain, columns=_wrap(traj, 8), keys=keys)
        sweep.__doc__ = sweep.__doc__.format(engines=plain, columns=_wrap(cols, 4))
        compare.__doc__ = compare.__doc__.format(engines=specs)
        optimize.__doc__ = optimize.__doc__.format(engines=plain,
                                                   metrics=_wrap(_undulab.optimize_metrics(), 8))


_fill_docs()

#: The program's commands that have no function here, and why. Every other command of
#: ``undulab --help`` must have one (tests/python/test_docs.py).
CLI_COMMANDS_WITHOUT_PYTHON = {
    "bench": "timings of this machine, printed as a table",
    "render": "pictures and videos written to files (use matplotlib on run(trajectory=True))",
    "figure": "the paper's figures written to files (sweep() gives their data)",
}

#: How the program's options map onto the functions' parameters, per command: a
#: parameter name, or None with the reason it has no counterpart (tests/python/test_docs.py
#: checks this against ``undulab COMMAND --help`` and the docstrings).
CLI_OPTIONS = {
    "run": {"SCENE": "scene", "--set": "overrides", "--json": None, "--trajectory": "trajectory",
            "--engine": "engine", "--quiet": None, "--help": None,
            "--from": None},  # a saved run's "inputs": json.load(f)["inputs"] in Python
    "sweep": {"SCENE": "scene", "--vary": "vary", "--set": "overrides", "--log": "log",
              "--engines": "engines", "--threads": "threads", "--out": None, "--resume": None,
              "--count": None, "--bench-fig4": None, "--quiet": None, "--help": None},
    "compare": {"SCENE": "scene", "--engines": "engines", "--set": "overrides",
                "--tolerance": "tolerances", "--format": None, "--report": None,
                "--dt-study": "dt_study", "--dt-levels": "dt_levels", "--native-law": "native_law",
                "--quiet": None,
                "--test-scale-mu-n": None, "--help": None,
                "--no-gates": None, "--min-checks": None},  # the result is a report, no gate
    "optimize": {"SCENE": "scene", "--vary": "vary", "--minimize": "minimize",
                 "--maximize": "maximize", "--target": "target", "--target-tol": "target_tol",
                 "--constraint": "constraint", "--starts": "starts", "--seed": "seed",
                 "--threads": "threads", "--max-evals": "max_evals", "--xtol": "xtol",
                 "--from": "x0", "--history": "history", "--set": "overrides",
                 "--engine": "engine", "--json": None, "--quiet": None, "--help": None},
}
