"""What the sessions of both UVS nodes (ROS 1 and ROS 2) share: the rest of a
:class:`uvs.protocols.Session`, derived from their arm and live features, and the closing of
their features, tracked target and task window."""

from __future__ import annotations

from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from uvs.features.layout import FeatureLayout
    from uvs.features.live import LiveFeatures
    from uvs.features.tracked import TrackedFeatures
    from uvs.interface.gui_run import GuiRun
    from uvs.protocols import Clock


class LiveSession:
    """A mixin for a node's session dataclass with ``arm``, ``features`` (the task region's
    live features), ``view`` (the task window, or None) and ``target`` (a tracked target
    region's live features, or None)."""

    features: LiveFeatures
    view: GuiRun | None
    target: LiveFeatures | None

    @property
    def source(self) -> LiveFeatures:
        return self.features

    @property
    def layout(self) -> FeatureLayout:
        return self.features.layout

    @property
    def clock(self) -> Clock:
        return self.arm.clock  # type: ignore[attr-defined]

    @property
    def tracked(self) -> TrackedFeatures:
        return self.features.tracked

    def close_live(self) -> None:
        """Close the task window, then the live features (the region's and the target's)."""
        if self.view is not None:
            self.view.gui.close()
        self.features.close()
        if self.target is not None:
            self.target.close()
