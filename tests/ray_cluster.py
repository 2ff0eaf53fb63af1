"""A throwaway Ray cluster of several nodes on this machine, for tests: each node is a
``ray start --block`` process with its own temp dir and free ports, no dashboard, token
authentication with a token file of its own (``RAY_AUTH_TOKEN_PATH``).

A node's processes are the ``ray start`` process's session (it is started in a new one: GCS,
raylet, agents) and their descendants (the workers, which start sessions of their own); a
node is killed by SIGKILL-ing exactly those, so nothing else on the machine (another Ray of the
same user, for instance) is touched, which ``ray stop`` would not guarantee.
"""

from __future__ import annotations

import contextlib
import json
import os
import secrets
import shutil
import signal
import socket
import subprocess
import sys
import tempfile
import time
from pathlib import Path

RAY = Path(sys.executable).with_name("ray")


def free_port() -> int:
    """A TCP port of 127.0.0.1 nobody listens on now."""
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def session_tree(session: int) -> set[int]:
    """The live (not zombie) processes of session ``session`` and all their descendants,
    from Linux ``/proc``."""
    table: dict[int, tuple[int, int]] = {}  # pid -> (parent pid, session id)
    for proc in Path("/proc").iterdir():
        if not proc.name.isdigit():
            continue
        try:  # "pid (comm) state ppid pgrp session ...": comm may hold spaces or ")"
            fields = (proc / "stat").read_text().rsplit(")", 1)[1].split()
        except OSError:  # gone
            continue
        if fields[0] != "Z":
            table[int(proc.name)] = (int(fields[1]), int(fields[3]))
    found = {pid for pid, (_, sid) in table.items() if sid == session}
    while more := {pid for pid, (ppid, _) in table.items() if ppid in found} - found:
        found |= more
    return found


class LocalRayCluster:
    """Nodes of one Ray cluster on this machine; use as a context manager (stops every node).

    Drivers connect to ``address`` (127.0.0.1) with ``env``. The nodes advertise the machine's
    own IP, not 127.0.0.1: Ray replaces a loopback ``--node-ip-address``, and a worker node in
    its loopback-only mode (``RAY_ENABLE_WINDOWS_OR_OSX_CLUSTER=0``) refuses to start
    ("Multi-node Ray clusters are not supported on Windows and OSX"). So start it in a network
    namespace of its own (``unshare --net``; ``tests/test_ablation_ray.py`` does), where the
    loopback device is the machine's only address.

    :param cpus: ``--num-cpus`` of each node started.
    :param env: extra environment of every node (and so of the workers), e.g. ``PYTHONPATH``.
    """

    def __init__(self, cpus: int = 1, env: dict[str, str] | None = None) -> None:
        self.cpus = cpus
        self.root = Path(tempfile.mkdtemp(prefix="ray"))  # short: Ray's socket paths ≤ 107
        token = self.root / "auth_token"
        token.write_text(secrets.token_hex(32))
        token.chmod(0o600)
        # whoever connects (nodes, drivers) needs the token
        self.env = {**os.environ, **(env or {}), "RAY_AUTH_TOKEN_PATH": str(token)}
        self.port = free_port()
        self.address = f"127.0.0.1:{self.port}"
        self.nodes: list[tuple[subprocess.Popen, Path]] = []

    def start_node(self, resources: dict[str, float] | None = None, timeout_s: float = 60
                   ) -> int:
        """Start the head (first call) or one more node, with ``resources`` (custom Ray
        resources, e.g. to pin a task to it) besides its CPUs; returns its index once it is
        up."""
        head = not self.nodes
        temp = self.root / f"n{len(self.nodes)}"
        temp.mkdir()
        cmd = [str(RAY), "start", "--block", "--num-cpus", str(self.cpus),
               "--node-ip-address", "127.0.0.1", "--temp-dir", str(temp),
               "--disable-usage-stats", "--object-store-memory", str(100 * 2**20),
               *(f"--{name}={free_port()}" for name in (
                   "node-manager-port", "object-manager-port", "metrics-export-port",
                   "dashboard-agent-listen-port", "dashboard-agent-grpc-port",
                   "runtime-env-agent-port"))]
        if resources:
            cmd.append(f"--resources={json.dumps(resources)}")
        if head:
            cmd += ["--head", f"--port={self.port}", "--include-dashboard=false",
                    f"--dashboard-port={free_port()}", f"--ray-client-server-port={free_port()}"]
        else:
            cmd += [f"--address={self.address}"]
        with open(temp / "start.log", "w") as log:  # the node writes its own copy of the fd
            proc = subprocess.Popen(cmd, env=self.env, stdout=log, stderr=subprocess.STDOUT,
                                    start_new_session=True)
        self.nodes.append((proc, temp))
        deadline = time.monotonic() + timeout_s
        while "Ray runtime started" not in (temp / "start.log").read_text():
            if proc.poll() is not None or time.monotonic() > deadline:
                raise RuntimeError(f"ray start of node {len(self.nodes) - 1} failed:\n"
                                   + (temp / "start.log").read_text()[-3000:])
            time.sleep(0.2)
        return len(self.nodes) - 1

    def kill_node(self, index: int, timeout_s: float = 30) -> int:
        """SIGKILL every process of node ``index`` (as a crashed machine), again while any is
        left (one may be starting); returns how many were killed."""
        proc, _ = self.nodes[index]
        killed: set[int] = set()
        deadline = time.monotonic() + timeout_s
        while (pids := session_tree(proc.pid)) and time.monotonic() < deadline:
            for pid in pids:
                with contextlib.suppress(ProcessLookupError):
                    os.kill(pid, signal.SIGKILL)
            killed.update(pids)
            time.sleep(0.1)
        proc.wait(timeout=timeout_s)
        return len(killed)

    def stop(self) -> None:
        """Kill every node's processes, the head last, and remove the temp dirs."""
        for index in reversed(range(len(self.nodes))):
            self.kill_node(index)
        shutil.rmtree(self.root, ignore_errors=True)

    def __enter__(self) -> LocalRayCluster:
        return self

    def __exit__(self, *exc: object) -> None:
        self.stop()
