"""A RealSense-like RGB-D camera rendered offscreen by MuJoCo.

One render per frame gives colour and aligned depth. Depth is the camera-z distance in metres
with the sensor's artefacts: Gaussian noise whose standard deviation grows with the square of
the distance, quantisation to the depth unit, and NaN out of range and at depth discontinuities
(object edges). Shadows and reflections are off. Frames come at most ``rate`` times per second of
the simulation clock: a read in the same frame period returns the same frame.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from uvs.errors import ParameterError, positive
from uvs.geometry import Intrinsics, PinholeCamera
from uvs.protocols import Clock, Frame
from uvs.sim.mujoco import mujoco


def check_intrinsics(intrinsics: Intrinsics) -> Intrinsics:
    """Refuse a principal point outside the image."""
    k = intrinsics
    for name, value, size in (("cx", k.cx, k.width), ("cy", k.cy, k.height)):
        if not 0 <= value <= size - 1:
            raise ParameterError(
                name, value, f"a principal point inside the image: 0 .. {size - 1}"
            )
    return intrinsics


@dataclass(frozen=True)
class DepthModel:
    """Depth artefacts of a RealSense D435/L515-like sensor (defaults are typical values)."""

    noise: float = 0.001  # standard deviation at 1 m (m); scales with depth^2
    unit: float = 0.001  # quantisation step (m): the sensor's 1 mm depth unit
    min_range: float = 0.2  # m
    max_range: float = 6.0  # m
    edge_jump: float = 0.05  # NaN where a neighbour's depth differs by more than this x depth

    def __post_init__(self) -> None:
        for name in ("noise", "unit", "edge_jump"):
            value = getattr(self, name)
            if not (np.isfinite(value) and value >= 0):
                raise ParameterError(name, value, "a finite number >= 0")
        positive("min_range", self.min_range)
        if not (np.isfinite(self.max_range) and self.max_range > self.min_range):
            raise ParameterError("max_range", self.max_range, f"a number > {self.min_range}")

    def apply(self, depth: np.ndarray, rng: np.random.Generator) -> np.ndarray:
        """The measured depth image (float32 m, NaN invalid) from the true one."""
        z = depth.astype(np.float32)
        valid = (z >= self.min_range) & (z <= self.max_range)
        if self.edge_jump:
            valid &= ~self._edges(z)
        if self.noise:
            zv = z[valid]
            z[valid] = zv + rng.standard_normal(zv.size, dtype=np.float32) * (
                np.float32(self.noise) * zv * zv
            )
        if self.unit:
            z = np.round(z / np.float32(self.unit)) * np.float32(self.unit)
        z[~valid] = np.nan
        return z

    def _edges(self, z: np.ndarray) -> np.ndarray:
        """Pixels whose depth jumps by more than ``edge_jump`` x depth to a 4-neighbour."""
        edges = np.zeros(z.shape, bool)
        dv = np.abs(np.diff(z, axis=0)) > np.float32(self.edge_jump) * z[1:]
        du = np.abs(np.diff(z, axis=1)) > np.float32(self.edge_jump) * z[:, 1:]
        edges[1:] |= dv
        edges[:-1] |= dv
        edges[:, 1:] |= du
        edges[:, :-1] |= du
        return edges


REALSENSE_DEPTH = DepthModel()


class OffscreenRenderer:
    """An offscreen OpenGL context rendering model cameras to RGB and metric depth."""

    def __init__(self, model: mujoco.MjModel, width: int, height: int) -> None:
        if width > model.vis.global_.offwidth or height > model.vis.global_.offheight:
            raise ParameterError(
                "resolution",
                (width, height),
                f"at most the model's offscreen buffer "
                f"{model.vis.global_.offwidth}x{model.vis.global_.offheight}",
            )
        self.model, self.width, self.height = model, width, height
        self._context = mujoco.GLContext(width, height)
        self._context.make_current()
        self._mjr = mujoco.MjrContext(model, mujoco.mjtFontScale.mjFONTSCALE_100)
        mujoco.mjr_setBuffer(mujoco.mjtFramebuffer.mjFB_OFFSCREEN, self._mjr)
        self._mjr.readDepthMap = mujoco.mjtDepthMap.mjDEPTH_ZEROFAR
        self._scene = mujoco.MjvScene(model, maxgeom=1000)
        for flag in (
            mujoco.mjtRndFlag.mjRND_SHADOW,
            mujoco.mjtRndFlag.mjRND_REFLECTION,
            mujoco.mjtRndFlag.mjRND_SKYBOX,
        ):
            self._scene.flags[flag] = False
        self._option = mujoco.MjvOption()
        self._camera = mujoco.MjvCamera()
        self._camera.type = mujoco.mjtCamera.mjCAMERA_FIXED
        self._rect = mujoco.MjrRect(0, 0, width, height)
        extent = model.stat.extent
        self._near, self._far = model.vis.map.znear * extent, model.vis.map.zfar * extent

    def render(self, data: mujoco.MjData, camera: int) -> tuple[np.ndarray, np.ndarray]:
        """RGB (H, W, 3) uint8 and true depth (H, W) float32 metres of model camera ``camera``."""
        mujoco.mj_kinematics(self.model, data)  # poses of the current qpos (mj_step lags one)
        self._camera.fixedcamid = camera
        mujoco.mjv_updateScene(
            self.model,
            data,
            self._option,
            None,
            self._camera,
            mujoco.mjtCatBit.mjCAT_ALL,
            self._scene,
        )
        self._context.make_current()
        mujoco.mjr_render(self._rect, self._scene, self._mjr)
        rgb = np.empty((self.height, self.width, 3), np.uint8)
        buffer = np.empty((self.height, self.width), np.float32)
        mujoco.mjr_readPixels(rgb, buffer, self._rect, self._mjr)
        near, far = self._near, self._far  # reversed z: 1 at the near plane, 0 at the far one
        depth = np.float32(near * far) / (np.float32(near) + buffer * np.float32(far - near))
        return np.ascontiguousarray(rgb[::-1]), np.ascontiguousarray(depth[::-1])

    def close(self) -> None:
        """Free the GL resources (needed before exit with OSMesa)."""
        if self._context is not None:
            self._context.make_current()
            self._mjr.free()
            self._context.free()
            self._context = None


class RGBDCamera:
    """A model camera as a :class:`uvs.protocols.Camera`: frames stamped by the sim clock."""

    def __init__(
        self,
        renderer: OffscreenRenderer,
        data: mujoco.MjData,
        name: str,
        pinhole: PinholeCamera,
        clock: Clock,
        *,
        rate: float = 30.0,
        depth: DepthModel | None = REALSENSE_DEPTH,
        rgb_noise: float = 0.0,
        rng: np.random.Generator | None = None,
    ) -> None:
        model = renderer.model
        names = [model.camera(i).name for i in range(model.ncam)]
        if name not in names:
            raise ParameterError("camera", name, f"one of {', '.join(names)}")
        self.intrinsics = check_intrinsics(pinhole.intrinsics)
        if (self.intrinsics.width, self.intrinsics.height) != (renderer.width, renderer.height):
            raise ParameterError(
                "intrinsics",
                self.intrinsics,
                f"the renderer's {renderer.width}x{renderer.height} image",
            )
        if not (np.isfinite(rgb_noise) and rgb_noise >= 0):
            raise ParameterError("rgb_noise", rgb_noise, "a finite number >= 0")
        self.name, self.pinhole, self.clock = name, pinhole, clock
        self.rate = positive("rate", rate)
        self.depth_model, self.rgb_noise = depth, rgb_noise
        self.rng = rng or np.random.default_rng(0)
        self._renderer, self._data, self._id = renderer, data, names.index(name)
        self._last: tuple[int, Frame] | None = None

    def read(self) -> Frame:
        """The frame of the current frame period (rendered on the first read in it)."""
        now = self.clock.now()
        period = int(np.floor(now * self.rate + 1e-9))
        if self._last is not None and self._last[0] == period:
            return self._last[1]
        rgb, true_depth = self._renderer.render(self._data, self._id)
        if self.rgb_noise:
            noisy = rgb + self.rng.normal(0.0, self.rgb_noise, rgb.shape)
            rgb = np.clip(np.round(noisy), 0, 255).astype(np.uint8)
        depth = None if self.depth_model is None else self.depth_model.apply(true_depth, self.rng)
        frame = Frame(rgb=rgb, depth=depth, stamp=now, intrinsics=self.intrinsics)
        self._last = (period, frame)
        return frame
