"""Pipelines and marker detection on a Dask cluster, into one shared store (docs/cluster.md).

Imported only by ``cutpipe run --scheduler``: dask is not loaded otherwise.
"""
