"""Planning many scenes on a Ray cluster: each Ray task plans a chunk of scene files with
:func:`grasp_rs.plan_many` on its node's cores. :func:`plan_many_ray` returns the results;
:func:`write_dataset_ray` writes them as a resumable JSON Lines dataset (one shard per
chunk, merged in input order at the end).

Scene files (and the URDF and meshes they name) must be readable at the same paths on every
node, e.g. on a shared file system. Results come back in input order, one dict per item:
the plan report, or ``{"error": ..., "source": ...}`` for an item that could not be planned
(exactly what :func:`grasp_rs.plan_many` returns; nothing raises per item).

Example::

    import ray
    from grasp_rs.ray_batch import plan_many_ray

    ray.init()  # or ray.init(address="auto") on a cluster
    reports = plan_many_ray(["a.toml", "b.toml"], chunk_size=16)

Dataset generation that survives lost nodes and reruns::

    from grasp_rs.ray_batch import write_dataset_ray

    ray.init(address="auto")
    summary = write_dataset_ray(scene_files, "out/", chunk_size=16)
    # out/dataset.jsonl: one line per item, input order; out/shards/: one file per chunk

Grasp datasets (the records of ``grasp dataset``) from a manifest::

    from grasp_rs.ray_batch import write_grasp_dataset_ray

    summary = write_grasp_dataset_ray("objects.toml", "out/", grasps=10, template="t.toml")
    # out/grasps.jsonl and out/objects.jsonl: the lines `grasp dataset` writes

This module needs ``ray`` (``pip install ray``); ``grasp_rs`` itself does not.
"""

from __future__ import annotations

import json
import os
import pathlib
import tempfile
import time
from collections.abc import Callable, Iterator, Sequence
from typing import Any, TypedDict

import ray

import grasp_rs

__all__ = [
    "DatasetSummary",
    "GraspDatasetSummary",
    "plan_many_ray",
    "write_dataset_ray",
    "write_grasp_dataset_ray",
]

#: Test hook: seconds each chunk task sleeps before planning (read on the node running
#: it), so that a test can stop a node while its tasks run. Unset or 0 in normal use.
CHUNK_DELAY_ENV = "GRASP_RS_RAY_CHUNK_DELAY"

#: The dataset's description in its output directory (items and chunking); a rerun must
#: match it.
MANIFEST_NAME = "manifest.json"
#: The merged dataset in the output directory.
MERGED_NAME = "dataset.jsonl"
SHARD_DIR = "shards"
#: The grasp records and object summaries of :func:`write_grasp_dataset_ray` (the file
#: names of ``grasp dataset``).
GRASPS_NAME = "grasps.jsonl"
OBJECTS_NAME = "objects.jsonl"


@ray.remote
def _plan_chunk(paths: list[str], jobs: int | None) -> list[dict[str, Any]]:
    return grasp_rs.plan_many(paths, jobs=jobs)


@ray.remote
def _plan_chunk_on_node(paths: list[str], jobs: int | None) -> tuple[str, list[dict[str, Any]]]:
    delay = float(os.environ.get(CHUNK_DELAY_ENV) or 0.0)
    if delay > 0.0:
        time.sleep(delay)
    node = ray.get_runtime_context().get_node_id()
    return node, grasp_rs.plan_many(paths, jobs=jobs)


@ray.remote
def _plan_dataset_chunk(
    manifest: str, template: str | None, indices: list[int], options: dict[str, Any]
) -> tuple[str, list[dict[str, Any]]]:
    delay = float(os.environ.get(CHUNK_DELAY_ENV) or 0.0)
    if delay > 0.0:
        time.sleep(delay)
    node = ray.get_runtime_context().get_node_id()
    return node, grasp_rs.plan_dataset(manifest, indices=indices, template=template, **options)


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


class DatasetSummary(TypedDict):
    """What :func:`write_dataset_ray` did."""

    #: The merged JSON Lines file (one line per item, input order).
    merged: str
    #: Items in the dataset.
    items: int
    #: Chunks in the dataset.
    chunks: int
    #: Chunks planned by this run (the others were complete already).
    planned_chunks: list[int]
    #: Chunks found complete and not planned again.
    skipped_chunks: list[int]
    #: Ray node id that planned each chunk of this run (chunk index as a string key).
    nodes: dict[str, str]


def _write_atomic(path: pathlib.Path, text: str) -> None:
    """Writes ``text`` to a temporary file beside ``path``, syncs it and renames it over."""
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    try:
        with os.fdopen(fd, "w", encoding="utf-8") as f:
            f.write(text)
            f.flush()
            os.fsync(f.fileno())
        os.replace(tmp, path)
    except BaseException:
        pathlib.Path(tmp).unlink(missing_ok=True)
        raise


def _read_shard(path: pathlib.Path) -> list[dict[str, Any]]:
    """The records of a shard; a last line cut short (no newline, or not JSON) is dropped.

    A line before the last that is not JSON raises ``ValueError`` naming the shard."""
    try:
        text = path.read_text(encoding="utf-8")
    except FileNotFoundError:
        return []
    lines = text.split("\n")
    # After the last newline: "" for a complete file, else a cut line.
    lines.pop()
    records = []
    for n, line in enumerate(lines, start=1):
        try:
            records.append(json.loads(line))
        except json.JSONDecodeError as e:
            if n == len(lines):
                break  # a cut last line (written up to its newline but not valid)
            raise ValueError(f"{path}: line {n} is not JSON: {e}") from None
    return records


def _shard_path(out: pathlib.Path, chunk: int) -> pathlib.Path:
    return out / SHARD_DIR / f"chunk-{chunk:06d}.jsonl"


def _check_manifest(out: pathlib.Path, manifest: dict[str, Any]) -> None:
    path = out / MANIFEST_NAME
    if path.exists():
        found = json.loads(path.read_text(encoding="utf-8"))
        if found != manifest:
            raise ValueError(
                f"{path}: the output directory holds a dataset of other items or another "
                "chunk_size; use a new directory (or remove it) to start over"
            )
    else:
        _write_atomic(path, json.dumps(manifest, indent=1) + "\n")


def _complete_shards(
    out: pathlib.Path, sizes: list[int], what: str
) -> Iterator[list[dict[str, Any]]]:
    """The records of each chunk's shard, chunk order, one shard in memory at a time;
    ``RuntimeError`` naming the chunk when a shard holds fewer than ``sizes[c]`` ``what``."""
    for c, size in enumerate(sizes):
        records = _read_shard(_shard_path(out, c))
        if len(records) != size:
            raise RuntimeError(f"shard of chunk {c} has {len(records)} of {size} {what}")
        yield records


def _merge_shards(out: pathlib.Path, sizes: list[int], merged: pathlib.Path) -> None:
    """Concatenates the shards, chunk order, into ``merged`` (atomically, one shard in
    memory at a time)."""
    fd, tmp = tempfile.mkstemp(dir=merged.parent, prefix=f".{merged.name}.", suffix=".tmp")
    try:
        with os.fdopen(fd, "w", encoding="utf-8") as f:
            for records in _complete_shards(out, sizes, "records"):
                f.writelines(json.dumps(r) + "\n" for r in records)
            f.flush()
            os.fsync(f.fileno())
        os.replace(tmp, merged)
    except BaseException:
        pathlib.Path(tmp).unlink(missing_ok=True)
        raise


def write_dataset_ray(
    items: Sequence[str | os.PathLike[str]],
    out_dir: str | os.PathLike[str],
    *,
    chunk_size: int = 8,
    jobs_per_task: int | None = 1,
    num_cpus_per_task: float = 1.0,
    max_retries: int = 5,
    spread: bool = True,
) -> DatasetSummary:
    """Plans the scene files ``items`` on the Ray cluster into a resumable JSON Lines dataset.

    Each chunk of ``chunk_size`` items is one Ray task (``num_cpus_per_task`` CPUs,
    ``jobs_per_task`` threads, retried up to ``max_retries`` times when its node or worker
    dies; ``spread`` spreads the tasks over the nodes). Its records — one per item, exactly
    what :func:`grasp_rs.plan_many` returns for it (the plan report, or ``{"error",
    "source"}``) — are written by the driver as ``out_dir/shards/chunk-NNNNNN.jsonl``
    atomically (a temporary file renamed), so a shard under its final name is complete.

    A rerun with the same items and ``chunk_size`` (checked against
    ``out_dir/manifest.json``) resumes: a chunk whose shard holds all its records is not
    planned again; a shard with fewer records (e.g. a last line cut short, which is
    dropped) is planned again. Finally the shards are merged in input order into
    ``out_dir/dataset.jsonl`` (atomically). Ray must be initialised (:func:`ray.init`).
    """
    _check_run(chunk_size, max_retries)
    paths = [os.fspath(p) for p in items]
    out = pathlib.Path(out_dir)
    (out / SHARD_DIR).mkdir(parents=True, exist_ok=True)
    _check_manifest(out, {"chunk_size": chunk_size, "items": paths})
    chunks = [paths[i : i + chunk_size] for i in range(0, len(paths), chunk_size)]
    task = _chunk_task(_plan_chunk_on_node, num_cpus_per_task, max_retries, spread)
    done, nodes = _run_chunks(out, chunks, lambda chunk: task.remote(chunk, jobs_per_task))
    merged = out / MERGED_NAME
    _merge_shards(out, [len(chunk) for chunk in chunks], merged)
    return {
        "merged": os.fspath(merged),
        "items": len(paths),
        "chunks": len(chunks),
        "planned_chunks": [c for c in range(len(chunks)) if not done[c]],
        "skipped_chunks": [c for c in range(len(chunks)) if done[c]],
        "nodes": nodes,
    }


def _check_run(chunk_size: int, max_retries: int) -> None:
    if chunk_size < 1:
        raise ValueError(f"chunk_size must be at least 1, got {chunk_size}")
    if max_retries < 0:
        raise ValueError(f"max_retries must be at least 0, got {max_retries}")


def _chunk_task(remote: Any, num_cpus: float, max_retries: int, spread: bool) -> Any:
    """The chunk task ``remote`` with its resources, retries (a lost node or worker, not an
    exception) and scheduling."""
    return remote.options(
        num_cpus=num_cpus,
        max_retries=max_retries,
        retry_exceptions=False,
        scheduling_strategy="SPREAD" if spread else "DEFAULT",
    )


def _run_chunks(
    out: pathlib.Path, chunks: Sequence[Sequence[Any]], submit: Callable[[Any], Any]
) -> tuple[list[bool], dict[str, str]]:
    """Submits (``submit(chunk)`` gives a Ray ref of ``(node, records)``) every chunk whose
    shard is not complete, and writes each chunk's records as its shard (atomically) as its
    task finishes. Returns which chunks were complete already and the node of each chunk
    planned."""
    done = [len(_read_shard(_shard_path(out, c))) == len(chunk) for c, chunk in enumerate(chunks)]
    pending = {submit(chunk): c for c, chunk in enumerate(chunks) if not done[c]}
    nodes: dict[str, str] = {}
    while pending:
        ready, _ = ray.wait(list(pending), num_returns=1)
        for ref in ready:
            c = pending.pop(ref)
            node, records = ray.get(ref)
            nodes[str(c)] = node
            _write_atomic(
                _shard_path(out, c), "".join(json.dumps(r) + "\n" for r in records)
            )
    return done, nodes


class GraspDatasetSummary(TypedDict):
    """What :func:`write_grasp_dataset_ray` did."""

    #: The merged grasp records (``grasps.jsonl``) and object summaries (``objects.jsonl``).
    grasps_file: str
    objects_file: str
    #: Objects in the manifest, grasp records in the dataset.
    objects: int
    grasps: int
    #: Objects with at least 1 and at least 5 grasps.
    with_grasp: int
    with_five: int
    #: Chunks in the dataset, chunks planned by this run, chunks complete already.
    chunks: int
    planned_chunks: list[int]
    skipped_chunks: list[int]
    #: Ray node id that planned each chunk of this run (chunk index as a string key).
    nodes: dict[str, str]


def write_grasp_dataset_ray(
    manifest: str | os.PathLike[str],
    out_dir: str | os.PathLike[str],
    *,
    grasps: int = 10,
    template: str | os.PathLike[str] | None = None,
    verify: bool = False,
    chunk_size: int = 8,
    jobs_per_task: int | None = 1,
    num_cpus_per_task: float = 1.0,
    max_retries: int = 5,
    spread: bool = True,
) -> GraspDatasetSummary:
    """``grasp dataset MANIFEST --out OUT_DIR --grasps-per-object GRASPS`` on a Ray cluster.

    The manifest (read on every node at the same path, as the meshes and template it
    names) is cut into chunks of ``chunk_size`` objects; each chunk is one Ray task
    planning its objects with :func:`grasp_rs.plan_dataset` (tasks, retries and ``spread``
    as in :func:`write_dataset_ray`). A chunk's shard ``out_dir/shards/chunk-NNNNNN.jsonl``
    holds one line per object, ``{"object": summary, "grasps": [record, ...]}``, written
    atomically by the driver; a rerun with the same arguments (checked against
    ``out_dir/manifest.json``) plans only the chunks whose shard is incomplete (a cut last
    line is dropped). Finally ``out_dir/grasps.jsonl`` and ``out_dir/objects.jsonl`` are
    written in manifest order: the same record types, fields and order as ``grasp
    dataset``'s files (no Parquet table; ``objects.jsonl``'s ``elapsed_ms`` is each
    object's own time). Ray must be initialised.
    """
    _check_run(chunk_size, max_retries)
    if grasps < 1:
        raise ValueError(f"grasps must be at least 1, got {grasps}")
    manifest_path = os.path.abspath(os.fspath(manifest))
    template_path = None if template is None else os.path.abspath(os.fspath(template))
    ids = grasp_rs.manifest_objects(manifest_path, template=template_path)
    out = pathlib.Path(out_dir)
    (out / SHARD_DIR).mkdir(parents=True, exist_ok=True)
    options: dict[str, Any] = {"grasps": grasps, "verify": verify, "jobs": jobs_per_task}
    _check_manifest(
        out,
        {
            "manifest": manifest_path,
            "template": template_path,
            "objects": ids,
            "grasps": grasps,
            "verify": verify,
            "chunk_size": chunk_size,
        },
    )
    indices = list(range(len(ids)))
    chunks = [indices[i : i + chunk_size] for i in range(0, len(ids), chunk_size)]
    task = _chunk_task(_plan_dataset_chunk, num_cpus_per_task, max_retries, spread)
    done, nodes = _run_chunks(
        out, chunks, lambda chunk: task.remote(manifest_path, template_path, chunk, options)
    )
    counts = _merge_grasp_shards(out, [len(c) for c in chunks])
    return {
        "grasps_file": os.fspath(out / GRASPS_NAME),
        "objects_file": os.fspath(out / OBJECTS_NAME),
        "objects": len(ids),
        "grasps": sum(counts),
        "with_grasp": sum(1 for n in counts if n >= 1),
        "with_five": sum(1 for n in counts if n >= 5),
        "chunks": len(chunks),
        "planned_chunks": [c for c in range(len(chunks)) if not done[c]],
        "skipped_chunks": [c for c in range(len(chunks)) if done[c]],
        "nodes": nodes,
    }


def _merge_grasp_shards(out: pathlib.Path, sizes: list[int]) -> list[int]:
    """Writes ``grasps.jsonl`` and ``objects.jsonl`` from the shards (chunk order, each
    file atomically); returns the grasps of each object."""
    grasp_lines: list[str] = []
    object_lines: list[str] = []
    counts: list[int] = []
    for entries in _complete_shards(out, sizes, "objects"):
        for e in entries:
            grasp_lines.extend(json.dumps(g) + "\n" for g in e["grasps"])
            object_lines.append(json.dumps(e["object"]) + "\n")
            counts.append(len(e["grasps"]))
    _write_atomic(out / GRASPS_NAME, "".join(grasp_lines))
    _write_atomic(out / OBJECTS_NAME, "".join(object_lines))
    return counts
