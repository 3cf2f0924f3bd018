"""scripts/follow_aggregate.py: an aggregate's members followed to a later analysis."""

from __future__ import annotations

import numpy as np
import pytest


@pytest.fixture(scope="module")
def script(load_script):
    return load_script("follow_aggregate")


def _result(label, classes):
    return {"_label": np.array(label), "aggregates": [{"index": k + 1, "class": c} for k, c in enumerate(classes)]}


def test_members_are_the_particles_labelled_with_the_aggregate(script):
    first = _result([-1, 0, 0, 1, -2, 0], ["bounded", "merging"])
    assert script.members(first, 1).tolist() == [1, 2, 5]
    assert script.members(first, 2).tolist() == [3]
    with pytest.raises(ValueError, match="aggregate 3 does not exist: this snapshot has 2"):
        script.members(first, 3)


def test_fate_splits_the_members_by_where_they_are_later(script):
    # six followed particles: one in the central body, two in a bounded aggregate, one in a
    # merging one, one isolated (eq. 17) and one unlinked; the last two both count as isolated
    later = _result([-1, 1, 0, 0, -1, -2, -3, 1], ["bounded", "merging"])
    idx = np.array([1, 2, 3, 4, 5, 6])
    split = script.fate(later, idx, np.ones(6))
    assert split == pytest.approx({"central": 1 / 6, "merging": 1 / 6, "bounded": 2 / 6, "escaping": 0.0,
                                   "isolated": 2 / 6})
    weighted = script.fate(later, idx, np.array([0, 0, 0, 3.0, 0, 1.0]))  # by mass
    assert weighted["central"] == pytest.approx(0.75) and weighted["isolated"] == pytest.approx(0.25)
