"""The simulated system on one machine: rosmaster, ``uvs ros sim-wam`` and ``uvs ros servo``.

Each runs in its own process (and session, so Ctrl-C reaches only the launcher, which stops them
in order: the UVS node first, then the wam_node, then the master), stopped by its PID. On Linux
a launcher that dies without stopping them (killed) takes them along: each gets SIGTERM, which
the nodes handle as Ctrl-C. Everything binds to ``address`` (127.0.0.1 by default) through
ROS_IP / ROS_HOSTNAME. The graph runs on the simulation's time: ``/use_sim_time`` is set on the
master before any node starts (the simulated wam_node publishes ``/clock``).
"""

from __future__ import annotations

import ctypes
import logging
import os
import signal
import socket
import subprocess
import sys
import time
from pathlib import Path
from typing import IO

from uvs.ros.env import RosUnavailable, check_master, import_ros

log = logging.getLogger(__name__)

STOP_TIMEOUT = 5.0  # s per process before it is killed
PR_SET_PDEATHSIG = 1  # prctl(2): the signal a process gets when its parent dies


def _die_with_parent() -> None:
    """In a new child, before it runs its program: SIGTERM once the thread that started it
    ends (the launcher's main thread: when the launcher dies), on Linux."""
    if sys.platform.startswith("linux"):
        ctypes.CDLL(None).prctl(PR_SET_PDEATHSIG, signal.SIGTERM)


def free_port(address: str = "127.0.0.1") -> int:
    with socket.socket() as s:
        s.bind((address, 0))
        return s.getsockname()[1]


def ros_environment(address: str, port: int, home: Path) -> dict[str, str]:
    """The variables that put a ROS 1 process on the master at ``address:port``, bound there."""
    return {
        "ROS_MASTER_URI": f"http://{address}:{port}",
        "ROS_IP": address,
        "ROS_HOSTNAME": address,
        "ROS_HOME": str(home),
        "ROS_LOG_DIR": str(home / "log"),
    }


def use_sim_time(on: bool, uri: str | None = None) -> None:
    """Set the graph's ``/use_sim_time`` on the master at ``uri`` (default: ROS_MASTER_URI):
    the nodes that start afterwards follow ``/clock``."""
    rosgraph = import_ros("rosgraph")
    rosgraph.Master("/uvs_sim_time", master_uri=uri).setParam("/use_sim_time", on)


class RosSystem:
    """Processes on one master, stopped by PID in reverse start order on ``close``."""

    def __init__(self, address: str, port: int, home: Path) -> None:
        self.address, self.port, self.home = address, port, home
        home.mkdir(parents=True, exist_ok=True)
        self.env = {**os.environ, **ros_environment(address, port, home)}
        self.uri = self.env["ROS_MASTER_URI"]
        self.processes: list[tuple[str, subprocess.Popen]] = []

    def __enter__(self) -> RosSystem:
        return self

    def __exit__(self, *_exc: object) -> None:
        self.close()

    def _start(self, name: str, argv: list[str], output: IO | None) -> subprocess.Popen:
        with (self.home / f"{name}.log").open("w") as logfile:  # the child keeps its own copy
            process = subprocess.Popen(
                argv,
                env=self.env,
                stdout=output or logfile,
                stderr=subprocess.STDOUT,
                start_new_session=True,
                preexec_fn=_die_with_parent,
            )
        self.processes.append((name, process))
        log.info("started %s (PID %d): %s", name, process.pid, " ".join(argv))
        return process

    def start_master(self, timeout: float = 15.0) -> subprocess.Popen:
        """rosmaster on ``address:port``, with ``/use_sim_time`` set; refuses a port that is
        already in use."""
        try:
            check_master(self.uri, timeout=0.5)
        except RosUnavailable:
            pass
        else:
            raise RosUnavailable(f"{self.address}:{self.port} is in use (another master?): --port")
        master = self._start("rosmaster", ["rosmaster", "--core", "-p", str(self.port)], None)
        deadline = time.monotonic() + timeout
        while True:
            try:
                check_master(self.uri, timeout=0.2)
                use_sim_time(True, self.uri)
                return master
            except (RosUnavailable, OSError):  # OSError: listening, not yet serving
                if master.poll() is not None or time.monotonic() > deadline:
                    raise RosUnavailable(
                        f"rosmaster did not start on {self.uri} (see {self.home / 'rosmaster.log'})"
                    ) from None
                time.sleep(0.1)

    def start_uvs(self, name: str, args: list[str], output: IO | None = None) -> subprocess.Popen:
        """``uvs ros <args>`` in a new process (output to ``<home>/<name>.log`` by default)."""
        return self._start(name, [sys.executable, "-m", "uvs.cli.main", "ros", *args], output)

    def state(self) -> tuple[list, list, list]:
        """The master's (publishers, subscribers, services), each [name, [nodes]]."""
        rosgraph = import_ros("rosgraph")
        return rosgraph.Master("/uvs_up", master_uri=self.uri).getSystemState()

    def advertised(self, topic: str) -> bool:
        return any(name == topic for name, _ in self.state()[0])

    def graph(self) -> str:
        """Nodes, topics (type, publishers -> subscribers) and services, one per line."""
        rosgraph = import_ros("rosgraph")
        master = rosgraph.Master("/uvs_up", master_uri=self.uri)
        publishers, subscribers, services = master.getSystemState()
        types = dict(master.getTopicTypes())
        subs = dict(subscribers)
        nodes = sorted({n for _, names in publishers + subscribers + services for n in names})
        lines = [f"ROS graph on {self.uri}", "nodes:", *(f"  {n}" for n in nodes), "topics:"]
        topics = sorted({t for t, _ in publishers} | set(subs))
        pubs = dict(publishers)
        for t in topics:
            lines.append(
                f"  {t} [{types.get(t, '?')}]  {', '.join(pubs.get(t, [])) or '-'} -> "
                f"{', '.join(subs.get(t, [])) or '-'}"
            )
        lines.append("services:")
        lines += [f"  {s}  ({', '.join(n)})" for s, n in sorted(services)]
        return "\n".join(lines)

    def close(self) -> None:
        """Stop every process by PID, last started first: SIGINT, then SIGKILL after a wait."""
        for name, process in reversed(self.processes):
            if process.poll() is None:
                process.send_signal(signal.SIGINT)
                try:
                    process.wait(timeout=STOP_TIMEOUT)
                except subprocess.TimeoutExpired:
                    log.warning("%s (PID %d) did not stop: killed", name, process.pid)
                    process.kill()
                    process.wait()
            log.info("%s (PID %d) exited with %s", name, process.pid, process.returncode)
        self.processes.clear()
