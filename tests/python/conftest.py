"""pytest fixtures of tests/python: the module under test is the `undulab` of
$PYTHONPATH (build/python, or an install), the program to compare it with is $UL_UNDULAB,
the data directories come from $UL_SCENES_DIR and $UL_TEST_DATA_DIR (tests/CMakeLists.txt
sets all four)."""
import json
import os
import subprocess

import pytest

UNDULAB = os.environ.get("UL_UNDULAB", "undulab")
SCENES = os.environ.get("UL_SCENES_DIR", "scenes")
DATA = os.environ.get("UL_TEST_DATA_DIR", "tests/data")


class Cli:
    """The undulab program: cli(args...) -> CompletedProcess (text)."""

    def __call__(self, *args, env=None, check=False):
        e = dict(os.environ)
        if env:
            e.update(env)
        return subprocess.run([UNDULAB, *args], capture_output=True, text=True, env=e, check=check)

    def json(self, *args):
        return json.loads(self(*args, check=True).stdout)

    def message(self, *args, env=None):
        """(exit code, the message of 'undulab CMD: message' on stderr, stdout)."""
        p = self(*args, env=env)
        err = p.stderr.rstrip("\n")
        prefix = "undulab %s: " % args[0]
        lines = [l[len(prefix):] if l.startswith(prefix) else l for l in err.split("\n")]
        return p.returncode, "\n".join(lines), p.stdout


@pytest.fixture(scope="session")
def cli():
    return Cli()


@pytest.fixture(scope="session")
def scenes():
    return SCENES


@pytest.fixture(scope="session")
def data_dir():
    return DATA
