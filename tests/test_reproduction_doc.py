"""docs/reproduction.md is generated from the committed result files (issue 6): the committed
document must be what the script renders from them, and the paper's census it prints must be
the one Table 2 implies."""

from __future__ import annotations

import importlib.util
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent


@pytest.fixture(scope="module")
def script():
    spec = importlib.util.spec_from_file_location("reproduction_script", ROOT / "scripts" / "reproduction.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_committed_document_is_the_rendering_of_the_committed_files(script):
    committed = (ROOT / "docs" / "reproduction.md").read_text()
    assert committed == script.render(), "docs/reproduction.md is stale: run python scripts/reproduction.py"


def test_paper_census_from_table_2(script):
    # x = 0.7: 523 impactor particles in the central body + two merging aggregates (674, 2)
    c = script._paper_census(0.70)
    assert c["M_m"] == pytest.approx(1199 / 1200) and c["M_b"] == 0 and c["M_e"] == 0
    assert c["M_iso"] == pytest.approx(1 / 1200)
    # x = 0.6: 964 merged; bounded 30 + 15; escaping 6 + 4 + 2 + 2; the rest isolated
    c = script._paper_census(0.60)
    assert (c["M_m"], c["M_b"], c["M_e"]) == pytest.approx((964 / 1200, 45 / 1200, 14 / 1200))
    assert sum(c.values()) == pytest.approx(1.0)
