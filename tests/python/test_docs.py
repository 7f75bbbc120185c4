"""The Python API's reference matches the program's --help: every option of `undulab
run`, `sweep`, `compare` and `optimize` maps to a parameter (or is marked as having none), the
docstrings name the option next to the parameter, and list the JSON keys, the engines
and the CSV columns the help texts list."""
import inspect
import re

import pytest

import undulab

FUNCS = {"run": undulab.run, "sweep": undulab.sweep, "compare": undulab.compare,
         "optimize": undulab.optimize}


def help_text(cli, cmd):
    p = cli(cmd, "--help", check=True)
    return p.stdout


def options(text):
    """Every --option a help text describes (at the start of an option line)."""
    return set(re.findall(r"^\s{2,}(?:-h, )?(--[a-z][a-z0-9-]*)", text, re.M)) | \
        set(re.findall(r"\[(--[a-z][a-z0-9-]*)", text))


def test_every_command_has_a_function_or_a_reason(cli):
    text = cli("--help", check=True).stdout
    block = text.split("commands:\n", 1)[1].split("\n\n", 1)[0]
    commands = re.findall(r"^  ([a-z][a-z0-9_-]*) ", block, re.M)
    assert "run" in commands
    for c in commands:
        assert c in undulab.CLI_OPTIONS or c in undulab.CLI_COMMANDS_WITHOUT_PYTHON, \
            "undulab %s has no Python function (add one, or say why in CLI_COMMANDS_WITHOUT_PYTHON)" % c
        if c in undulab.CLI_OPTIONS:
            assert callable(getattr(undulab, c))


@pytest.mark.parametrize("cmd", sorted(FUNCS))
def test_every_option_is_mapped(cli, cmd):
    table = undulab.CLI_OPTIONS[cmd]
    opts = options(help_text(cli, cmd))
    missing = sorted(o for o in opts if o not in table)
    assert not missing, "undulab %s --help has options the Python API does not map: %s" % (cmd, missing)
    stale = sorted(o for o in table if o.startswith("--") and o not in opts)
    assert not stale, "CLI_OPTIONS[%r] maps options the program no longer has: %s" % (cmd, stale)


@pytest.mark.parametrize("cmd", sorted(FUNCS))
def test_parameters_and_docstrings(cli, cmd):
    f = FUNCS[cmd]
    params = set(inspect.signature(f).parameters)
    doc = f.__doc__
    for opt, param in undulab.CLI_OPTIONS[cmd].items():
        if opt == "--help":
            continue
        assert "``%s" % opt in doc, "%s.__doc__ does not name %s" % (cmd, opt)
        if param is not None:
            assert param in params, "%s has no parameter %s (for %s)" % (cmd, param, opt)
            assert re.search(r"^    (\w+, )*%s\b" % param, doc, re.M), \
                "%s.__doc__ does not describe %s" % (cmd, param)
    # and every parameter mirrors an option
    assert params <= set(p for p in undulab.CLI_OPTIONS[cmd].values() if p)


def test_run_doc_lists_the_json_keys_and_engines(cli):
    text = help_text(cli, "run")
    keys_block = text.split("JSON keys", 1)[1].split("\nexit codes", 1)[0]
    keys = re.findall(r"^  ([a-z_]+)\s", keys_block, re.M)
    assert len(keys) > 20
    for k in keys:
        assert re.search(r"\b%s\b" % k, undulab.run.__doc__), k
    engines = re.findall(r"^  ([a-z]+) {3,}", text.split("\nengines:", 1)[1].split("\n\n", 1)[0], re.M)
    for e in engines:
        assert e in undulab.run.__doc__
    # the trajectory columns of --trajectory
    for col in ("com_x", "theta_1", "diss_friction", "energy"):
        assert col in undulab.run.__doc__


def test_sweep_doc_lists_the_csv_columns(cli):
    text = help_text(cli, "sweep")
    block = text.split("CSV columns:", 1)[1].split("Numbers use", 1)[0]
    cols = set(re.findall(r"E\.([a-z_]+)", block))
    assert len(cols) > 10
    for c in cols:
        assert "E.%s" % c in undulab.sweep.__doc__, c


def test_compare_doc_lists_the_json_keys(cli):
    text = help_text(cli, "compare")
    block = text.split("\njson: ", 1)[1].split("\ncsv:", 1)[0]
    words = set(re.findall(r"[a-z_]{3,}", block)) - {"one", "object", "per", "the", "scene", "text", "run"}
    flat = " ".join(undulab.compare.__doc__.split())
    for w in words:
        assert w in flat, w


def test_optimize_doc_lists_the_json_keys_and_metrics(cli):
    text = help_text(cli, "optimize")
    block = text.split("\nJSON keys: ", 1)[1].split("\n\n", 1)[0]
    words = set(re.findall(r"[a-z_]{3,}", block)) - {
        "the", "per", "and", "sum", "squared", "run", "undulab", "json", "point", "array",
        "them", "with", "several", "scenes", "key", "minimize", "maximize"}
    assert "failed_runs" in words and "local" in words
    flat = " ".join(undulab.optimize.__doc__.split())
    for w in words:
        assert "``%s``" % w in flat, w
    metrics = text.split("\nMETRIC (a numeric key", 1)[1].split("\n\n", 1)[0].split(": ", 1)[1]
    names = [m.strip() for m in " ".join(metrics.split()).split(",")]
    assert "speed" in names and "cot" in names
    for m in names:
        assert re.search(r"\b%s\b" % m, undulab.optimize.__doc__), m


def test_module_docs():
    assert undulab.__version__ and undulab.__doc__
    for name in undulab.__all__:
        assert getattr(undulab, name) is not None
