"""Recording a running arm's ``joint_states`` (time, position, velocity, effort) over ROS 1.

As the seed's listener did for identification: every message on ``{namespace}/joint_states``
with the arm's number of joints is kept, stamped by its header. Plain arrays out, so the
dynamics datasets (or anything else) can be built from them without this package.
"""

from __future__ import annotations

import logging
import time as wall
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np
from tqdm import tqdm

from uvs.errors import positive
from uvs.ros.env import check_master, import_ros

log = logging.getLogger(__name__)


@dataclass(frozen=True)
class JointStates:
    """Recorded samples: time (N,) s from the first sample; the signals (N, dof)."""

    time: np.ndarray
    position: np.ndarray
    velocity: np.ndarray
    effort: np.ndarray


def record_joint_states(
    dof: int,
    duration: float,
    *,
    namespace: str = "/wam",
    drive: Callable[[], None] | None = None,
    progress: bool = True,
) -> JointStates:
    """Listen to ``{namespace}/joint_states`` for ``duration`` s (wall time) on a running ROS.

    ``drive`` (e.g. a loop of :meth:`uvs.ros.wam_client.WamClient.move_to` over set-points) runs
    while the listener records; without it the recorder only listens.
    """
    positive("duration", duration)
    check_master()
    rospy = import_ros("rospy")
    from sensor_msgs.msg import JointState

    rows: list[tuple[float, Sequence[float], Sequence[float], Sequence[float]]] = []

    def on_state(msg) -> None:  # noqa: ANN001 (rospy message)
        if len(msg.position) == dof:
            rows.append((msg.header.stamp.to_sec(), msg.position, msg.velocity, msg.effort))

    if not rospy.core.is_initialized():
        rospy.init_node("uvs_joint_state_recorder", anonymous=True, disable_signals=True)
    sub = rospy.Subscriber(f"{namespace.rstrip('/')}/joint_states", JointState, on_state)
    start = wall.monotonic()
    try:
        if drive is not None:
            drive()
        with tqdm(total=duration, desc="recording", disable=not progress, unit="s") as bar:
            while (elapsed := wall.monotonic() - start) < duration:
                bar.n = round(min(elapsed, duration), 1)
                bar.refresh()
                wall.sleep(0.1)
    finally:
        sub.unregister()
    log.info("recorded %d joint states from %s", len(rows), namespace)
    t = np.array([r[0] for r in rows])
    q, qd, tau = (np.array([r[i] for r in rows], dtype=float).reshape(-1, dof) for i in (1, 2, 3))
    return JointStates(t - t[0] if t.size else t, q, qd, tau)
