"""docs/maps.md is generated from the committed files (docs/maps/, the plane definitions): the
committed document must be what scripts/maps.py renders from them."""

from __future__ import annotations

from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent


@pytest.fixture(scope="module")
def script(load_script):
    return load_script("maps")


def test_committed_document_is_the_rendering_of_the_committed_files(script):
    committed = (ROOT / "docs" / "maps.md").read_text()
    assert committed == script.render(), "docs/maps.md is stale: run python scripts/maps.py render"
