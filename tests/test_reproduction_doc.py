"""docs/reproduction.md is generated from the committed result files: the committed document must
be what the script renders from them (the computations: tests/test_reproduction.py)."""

from __future__ import annotations

from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent


@pytest.fixture(scope="module")
def script(load_script):
    return load_script("reproduction")


def test_committed_document_is_the_rendering_of_the_committed_files(script):
    committed = (ROOT / "docs" / "reproduction.md").read_text()
    assert committed == script.render(), "docs/reproduction.md is stale: run python scripts/reproduction.py"
