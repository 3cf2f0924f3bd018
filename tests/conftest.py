"""Shared fixtures: a per-session body cache, so tests never touch ~/.cache and relax each
small body once."""

import os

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
