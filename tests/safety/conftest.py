"""Fixtures: the CLI in-process and the small store of every kind."""

from tests.cli.conftest import cli  # noqa: F401
from tests.viz.small import small_pipeline, small_store  # noqa: F401
