"""Planning runs with rarer garbage collections, and the caller's thresholds come back afterwards."""

from __future__ import annotations

import gc

import pytest

from runtime.collection import THRESHOLDS, fewer_collections


def test_thresholds_are_raised_inside_and_restored_after_an_error() -> None:
    before = gc.get_threshold()
    with pytest.raises(RuntimeError), fewer_collections():
        assert gc.get_threshold() == tuple(max(a, b) for a, b in zip(before, THRESHOLDS, strict=True))
        raise RuntimeError("the planner failed")
    assert gc.get_threshold() == before


def test_higher_thresholds_of_the_caller_are_kept() -> None:
    before = gc.get_threshold()
    try:
        gc.set_threshold(10 * THRESHOLDS[0], 1, 100)
        with fewer_collections():
            assert gc.get_threshold() == (10 * THRESHOLDS[0], THRESHOLDS[1], 100)
        assert gc.get_threshold() == (10 * THRESHOLDS[0], 1, 100)
    finally:
        gc.set_threshold(*before)
