"""Planning many scenes on a Ray cluster: each Ray task plans a chunk of scene files with
:func:`grasp_rs.plan_many` on its node's cores.

Scene files (and the URDF and meshes they name) must be readable at the same paths on every
node, e.g. on a shared file system. Results come back in input order, one dict per item:
the plan report, or ``{"error": ..., "source": ...}`` for an item that could not be planned
(exactly what :func:`grasp_rs.plan_many` returns; nothing raises per item).

Example::

    import ray
    from grasp_rs.ray_batch import plan_many_ray

    ray.init()  # or ray.init(address="auto") on a cluster
    reports = plan_many_ray(["a.toml", "b.toml"], chunk_size=16)

This module needs ``ray`` (``pip install ray``); ``grasp_rs`` itself does not.
"""

from __future__ import annotations

import os
from collections.abc import Sequence
from typing import Any

import ray

import grasp_rs

__all__ = ["plan_many_ray"]


@ray.remote
def _plan_chunk(paths: list[str], jobs: int | None) -> list[dict[str, Any]]:
    return grasp_rs.plan_many(paths, jobs=jobs)


def plan_many_ray(
    items: Sequence[str | os.PathLike[str]],
    *,
    chunk_size: int = 8,
    jobs_per_task: int | None = 1,
    num_cpus_per_task: float = 1.0,
) -> list[dict[str, Any]]:
    """Plans the scene files ``items`` as Ray tasks of ``chunk_size`` items each.

    Each task reserves ``num_cpus_per_task`` CPUs and plans its chunk on
    ``jobs_per_task`` threads (``None``: every core of the node; then reserve them too).
    Ray must be initialised (:func:`ray.init`). Returns the dicts in input order.
    """
    if chunk_size < 1:
        raise ValueError(f"chunk_size must be at least 1, got {chunk_size}")
    paths = [os.fspath(p) for p in items]
    task = _plan_chunk.options(num_cpus=num_cpus_per_task)
    refs = [
        task.remote(paths[i : i + chunk_size], jobs_per_task)
        for i in range(0, len(paths), chunk_size)
    ]
    out: list[dict[str, Any]] = []
    for chunk in ray.get(refs):
        out.extend(chunk)
    return out
