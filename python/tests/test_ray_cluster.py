"""`grasp_rs.ray_batch.write_dataset_ray` on a real local Ray cluster of two nodes: a head
(`ray start --head`, custom resource `head`) and a worker node joining it with `--address`
(custom resource `worker`), one CPU each, so the chunk tasks land on both. The worker node
is killed (its whole process group) while it plans a chunk; the job still completes (the
task is retried on the head) with every item exactly once in input order. A rerun resumes:
complete shards are not planned again, and a shard whose last line was cut is.

Every process the fixture starts is stopped in its `finally`, also when the test fails.
"""

from __future__ import annotations

import json
import os
import pathlib
import shutil
import signal
import socket
import subprocess
import sys
import tempfile
import threading
import time
from collections.abc import Iterator
from typing import Any

import pytest
import ray

from grasp_rs.ray_batch import CHUNK_DELAY_ENV, SHARD_DIR, write_dataset_ray

from test_batch import SIZES, scene_text, strip

#: Seconds each chunk task waits before planning: long enough to stop a node mid-task.
CHUNK_DELAY = 1.5
ITEMS = 12
CHUNK_SIZE = 2
#: Faster detection of the dead node than Ray's defaults (GCS health checks).
SYSTEM_CONFIG = json.dumps(
    {
        "health_check_initial_delay_ms": 1000,
        "health_check_period_ms": 500,
        "health_check_timeout_ms": 500,
        "health_check_failure_threshold": 3,
    }
)
RAY = pathlib.Path(sys.executable).parent / "ray"


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


class Cluster:
    """The two nodes as process groups (`ray start --block` in a new session each)."""

    def __init__(self, temp_dir: pathlib.Path) -> None:
        self.temp_dir = temp_dir
        self.address = f"127.0.0.1:{free_port()}"
        self.env = dict(os.environ, RAY_USAGE_STATS_ENABLED="0")
        self.env[CHUNK_DELAY_ENV] = str(CHUNK_DELAY)
        self.nodes: dict[str, subprocess.Popen[bytes]] = {}

    def start(self, name: str, args: list[str]) -> None:
        log = open(self.temp_dir / f"{name}.log", "wb")
        self.nodes[name] = subprocess.Popen(
            [str(RAY), "start", "--block", "--num-cpus=1", *args],
            env=self.env,
            stdout=log,
            stderr=subprocess.STDOUT,
            stdin=subprocess.DEVNULL,
            start_new_session=True,
        )
        log.close()

    def kill(self, name: str) -> None:
        proc = self.nodes[name]
        try:
            os.killpg(proc.pid, signal.SIGKILL)
        except ProcessLookupError:
            pass
        proc.wait(timeout=30)

    def stop_all(self) -> None:
        for name in list(self.nodes):
            self.kill(name)
        # Anything of this session outside the groups (none expected) goes too.
        marker = str(self.temp_dir)
        for proc_dir in pathlib.Path("/proc").iterdir():
            if not proc_dir.name.isdigit() or int(proc_dir.name) == os.getpid():
                continue
            try:
                cmdline = (proc_dir / "cmdline").read_bytes().decode(errors="replace")
            except OSError:
                continue
            if marker in cmdline:
                try:
                    os.kill(int(proc_dir.name), signal.SIGKILL)
                except ProcessLookupError:
                    pass

    def log(self, name: str) -> str:
        return (self.temp_dir / f"{name}.log").read_text(errors="replace")[-3000:]


def alive_nodes() -> list[dict[str, Any]]:
    return [n for n in ray.nodes() if n["Alive"]]


@pytest.fixture
def cluster() -> Iterator[Cluster]:
    # Short, because Ray puts its Unix sockets under it.
    temp_dir = pathlib.Path(tempfile.mkdtemp(prefix="grray"))
    c = Cluster(temp_dir)
    try:
        c.start(
            "head",
            [
                "--head",
                f"--port={c.address.rsplit(':', 1)[1]}",
                '--resources={"head": 1}',
                "--include-dashboard=false",
                "--disable-usage-stats",
                f"--temp-dir={temp_dir}",
                f"--system-config={SYSTEM_CONFIG}",
            ],
        )
        c.start("worker", [f"--address={c.address}", '--resources={"worker": 1}'])
        deadline = time.monotonic() + 60
        while True:
            try:
                ray.init(address=c.address, log_to_driver=False)
                break
            except Exception:
                if time.monotonic() > deadline:
                    raise AssertionError(f"no cluster:\n{c.log('head')}") from None
                time.sleep(1)
        while len(alive_nodes()) < 2:
            assert time.monotonic() < deadline, f"worker did not join:\n{c.log('worker')}"
            time.sleep(0.5)
        yield c
    finally:
        if ray.is_initialized():
            ray.shutdown()
        c.stop_all()
        shutil.rmtree(temp_dir, ignore_errors=True)


def node_with(resource: str) -> str:
    (node,) = [n["NodeID"] for n in alive_nodes() if resource in n["Resources"]]
    return str(node)


def read_lines(path: str | pathlib.Path) -> list[dict[str, Any]]:
    return [json.loads(line) for line in pathlib.Path(path).read_text().splitlines()]


def test_dataset_survives_a_lost_node_and_resumes(
    cluster: Cluster, tmp_path: pathlib.Path
) -> None:
    items = []
    for i in range(ITEMS):
        p = tmp_path / f"scene_{i:02d}.toml"
        p.write_text(scene_text(SIZES[i % len(SIZES)]))
        items.append(p)
    out = tmp_path / "dataset"
    head, worker = node_with("head"), node_with("worker")

    # Stop the worker node once the first chunks are in (it is then planning another).
    killed = threading.Event()

    def kill_worker_mid_run() -> None:
        deadline = time.monotonic() + 60
        while time.monotonic() < deadline:
            if len(list((out / SHARD_DIR).glob("chunk-*.jsonl"))) >= 2:
                time.sleep(CHUNK_DELAY / 3)
                cluster.kill("worker")
                killed.set()
                return
            time.sleep(0.05)

    killer = threading.Thread(target=kill_worker_mid_run)
    killer.start()
    try:
        first = write_dataset_ray(items, out, chunk_size=CHUNK_SIZE)
    finally:
        killer.join()
    assert killed.is_set(), "the worker node was not stopped during the run"
    chunks = ITEMS // CHUNK_SIZE
    assert first["planned_chunks"] == list(range(chunks))
    assert first["skipped_chunks"] == []
    # Tasks ran on both nodes; the chunks the lost node was planning were redone elsewhere.
    ran_on = set(first["nodes"].values())
    assert worker in ran_on and head in ran_on, (ran_on, head, worker)
    assert worker not in {n["NodeID"] for n in alive_nodes()}

    # Every item exactly once, in input order, each a plan report.
    lines = read_lines(first["merged"])
    assert [pathlib.Path(r["scene"]["file"]).name for r in lines] == [p.name for p in items]
    assert all(r["status"] in ("feasible", "infeasible") for r in lines)

    # Rerun: everything is done; nothing is planned, the merge is the same.
    merged_before = pathlib.Path(first["merged"]).read_bytes()
    second = write_dataset_ray(items, out, chunk_size=CHUNK_SIZE)
    assert second["planned_chunks"] == [] and second["nodes"] == {}
    assert second["skipped_chunks"] == list(range(chunks))
    assert pathlib.Path(second["merged"]).read_bytes() == merged_before

    # A shard whose last line was cut (as by a crash mid-write) is planned again, alone.
    shard = out / SHARD_DIR / "chunk-000003.jsonl"
    text = shard.read_text()
    shard.write_text(text[: len(text) - len(text.splitlines()[-1]) // 2 - 1])
    third = write_dataset_ray(items, out, chunk_size=CHUNK_SIZE)
    assert third["planned_chunks"] == [3]
    assert [strip(r) for r in read_lines(third["merged"])] == [strip(r) for r in lines]

    # Another chunking of the same directory is refused.
    with pytest.raises(ValueError, match="manifest.json"):
        write_dataset_ray(items, out, chunk_size=3)
