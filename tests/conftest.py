"""Shared fixtures: a per-session body cache, so tests never touch ~/.cache and relax each
small body once; a loader for the scripts/ entries; and a stdout whose reader has gone."""

import importlib.util
import os
from pathlib import Path

import pytest


@pytest.fixture(scope="session", autouse=True)
def _body_cache(tmp_path_factory):
    path = tmp_path_factory.mktemp("body-cache")
    old = os.environ.get("PROTOIMPACT_CACHE")
    os.environ["PROTOIMPACT_CACHE"] = str(path)  # inherited by subprocesses too
    yield path
    if old is None:
        os.environ.pop("PROTOIMPACT_CACHE", None)
    else:
        os.environ["PROTOIMPACT_CACHE"] = old


@pytest.fixture(scope="session")
def load_script():
    """Imports ``scripts/<name>.py`` as a fresh module (the scripts are not part of the package)."""
    scripts = Path(__file__).resolve().parent.parent / "scripts"

    def load(name):
        spec = importlib.util.spec_from_file_location(f"{name}_script", scripts / f"{name}.py")
        module = importlib.util.module_from_spec(spec)
        spec.loader.exec_module(module)
        return module

    return load


class _ClosedPipe:
    """A stdout whose reader has gone, as in `protoimpact … --json out | head -1`."""

    def write(self, text):
        raise BrokenPipeError(32, "Broken pipe")

    def flush(self):
        pass


@pytest.fixture
def with_closed_stdout(monkeypatch):
    """Calls ``call(*args)`` with sys.stdout closed at the far end, and returns what it returns."""

    def run(call, *args):
        with monkeypatch.context() as patch:
            patch.setattr("sys.stdout", _ClosedPipe())
            return call(*args)

    return run
