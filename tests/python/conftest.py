import os
import pathlib
import subprocess

import pytest


@pytest.fixture(scope="session")
def cli():
    """Runs the travsim executable the module was built with; returns its stdout."""
    exe = os.environ["TRAVSIM_EXE"]

    def run(*args):
        done = subprocess.run([exe, *map(str, args)], capture_output=True, text=True)
        assert done.returncode == 0, f"travsim {' '.join(map(str, args))}: {done.stderr}"
        return done.stdout

    return run


@pytest.fixture
def scratch(request):
    root = pathlib.Path(os.environ.get("TRAVSIM_TEST_TMP", "/tmp/travsim_pytest")) / request.node.name
    if root.exists():
        subprocess.run(["rm", "-rf", str(root)], check=True)
    root.mkdir(parents=True)
    return root
