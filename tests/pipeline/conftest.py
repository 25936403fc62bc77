"""Fixtures: the small store of every kind (tests/viz/small.py)."""

from tests.viz.small import small_pipeline, small_store  # noqa: F401
