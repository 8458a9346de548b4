"""The one video writer (H.264 MP4), the one depth colour map and the run video."""

from __future__ import annotations

import av
import cv2
import numpy as np
import pytest
from PIL import Image

from uvs.errors import ParameterError
from uvs.features.layout import FeatureLayout
from uvs.geometry.camera import Intrinsics
from uvs.interface.colormap import DEPTH_CMAP, depth_image
from uvs.interface.media import VideoWriter
from uvs.interface.overlay import REGION_COLOR
from uvs.interface.run_video import VideoRecorder
from uvs.protocols import Frame, TrackState

W, H = 160, 120


def frames(count: int, width: int = W, height: int = H) -> list[np.ndarray]:
    """Smooth colour ramps that move: easy for a lossy codec, different in every frame."""
    u, v = np.meshgrid(np.arange(width), np.arange(height))
    return [
        np.stack([(u * 255 // width + 9 * k) % 256, v * 255 // height, np.full_like(u, 40 * k)], -1)
        .clip(0, 255)
        .astype(np.uint8)
        for k in range(count)
    ]


def read_back(path) -> tuple[av.video.stream.VideoStream, list[np.ndarray]]:
    """The video stream's codec context and its frames as RGB, decoded by PyAV."""
    with av.open(str(path)) as container:
        stream = container.streams.video[0]
        images = [f.to_ndarray(format="rgb24") for f in container.decode(stream)]
        return stream.codec_context, images


def test_frames_come_back_as_h264_yuv420p_close_to_what_was_written(tmp_path):
    written = frames(6)
    with VideoWriter(tmp_path / "v.mp4", fps=15) as writer:
        for image in written:
            writer.write(image)
    codec, images = read_back(tmp_path / "v.mp4")
    assert (codec.name, codec.pix_fmt, codec.width, codec.height) == ("h264", "yuv420p", W, H)
    assert len(images) == len(written)
    for got, sent in zip(images, written, strict=True):
        assert np.abs(got.astype(int) - sent).mean() < 3  # lossy, but the same picture
    capture = cv2.VideoCapture(str(tmp_path / "v.mp4"))  # OpenCV plays it too, at 15 fps
    assert capture.get(cv2.CAP_PROP_FPS) == pytest.approx(15)
    ok, bgr = capture.read()
    assert ok and np.abs(bgr[..., ::-1].astype(int) - written[0]).mean() < 3


def test_an_odd_size_is_padded_by_one_row_and_column(tmp_path):
    written = frames(2, width=W + 1, height=H + 1)
    with VideoWriter(tmp_path / "odd.mp4") as writer:
        for image in written:
            writer.write(image)
    codec, images = read_back(tmp_path / "odd.mp4")
    assert (codec.width, codec.height) == (W + 2, H + 2)
    assert np.abs(images[1][: H + 1, : W + 1].astype(int) - written[1]).mean() < 3


def test_an_unwritable_path_fails_at_once_naming_it(tmp_path):
    blocker = tmp_path / "a-file"
    blocker.write_text("not a folder")
    path = blocker / "v.mp4"
    with pytest.raises(ParameterError, match="output=") as error:
        VideoWriter(path, name="output")
    assert str(error.value).endswith(f"a writable video file (Not a directory: {path})")
    with pytest.raises(ParameterError, match="writable"):
        VideoWriter(tmp_path / "v.unknown-container")
    assert not (tmp_path / "v.unknown-container").exists()


def test_bad_frames_are_refused_and_no_frame_leaves_no_file(tmp_path):
    path = tmp_path / "v.mp4"
    writer = VideoWriter(path)
    with pytest.raises(ParameterError, match="uint8"):
        writer.write(np.zeros((H, W), np.uint8))
    writer.close()
    assert not path.exists()
    with VideoWriter(path) as writer:
        writer.write(frames(1)[0])
        with pytest.raises(ParameterError, match="first frame"):
            writer.write(frames(1, width=W + 2)[0])


def test_depth_image_uses_the_depth_colour_map_over_a_fixed_range():
    depth = np.array([[0.0, 1.0, 2.0, np.nan], [4.0, 8.0, -np.inf, 3.0]])
    rgb = depth_image(depth, max_depth=4.0)
    expected = DEPTH_CMAP(np.clip(np.nan_to_num(depth, nan=0, neginf=0) / 4.0, 0, 1), bytes=True)
    finite = np.isfinite(depth)
    np.testing.assert_array_equal(rgb[finite], expected[..., :3][finite])
    np.testing.assert_array_equal(rgb[~finite], 0)
    assert rgb.dtype == np.uint8 and rgb.shape == (2, 4, 3)


def _frame(image: np.ndarray, stamp: float) -> Frame:
    return Frame(image, None, stamp, Intrinsics.from_focal(float(W), W, H))


def test_the_run_video_writes_the_frames_it_is_given_with_the_region(tmp_path):
    layout = FeatureLayout.points([(W, H), (W, H)], 1)
    video = VideoRecorder(tmp_path / "run.mp4", layout, camera=1, fps=10, gif_every=2)
    corners = np.array([[40.0, 30.0], [120.0, 30.0], [120.0, 90.0], [40.0, 90.0]])
    state = TrackState(corners, corners.mean(axis=0), ok=True, score=1.0)
    for k in range(5):
        dark = np.full((H, W, 3), 5 * k, np.uint8)  # a different frame each time, all dark
        video(1, _frame(dark, k / 10), state)
        video(0, _frame(np.full_like(dark, 255), k / 10), state)  # another camera: ignored
    video.close(tmp_path / "run.gif")
    assert video.frames_written == 5
    codec, images = read_back(tmp_path / "run.mp4")
    assert codec.name == "h264" and len(images) == 5
    edge = images[-1][30, 80].astype(int)  # on the top edge of the tracked region
    assert np.abs(edge - REGION_COLOR).max() < 40
    assert images[-1][60, 10].max() < 40  # outside it: the dark frame, not camera 0's white
    with Image.open(tmp_path / "run.gif") as gif:
        assert gif.n_frames == 3 and gif.size == (W // 2, H // 2)  # frames 0, 2, 4, halved


def test_a_frame_after_the_close_is_dropped(tmp_path):
    """The tracking thread may hand over one more frame after the run closed the video: it does
    not start a new file over the finished one."""
    layout = FeatureLayout.points([(W, H)], 1)
    video = VideoRecorder(tmp_path / "run.mp4", layout)
    corners = np.array([[40.0, 30.0], [120.0, 30.0], [120.0, 90.0], [40.0, 90.0]])
    state = TrackState(corners, corners.mean(axis=0), ok=True, score=1.0)
    for k, image in enumerate(frames(3)):
        video(0, _frame(image, k / 30), state)
    video.close()
    video(0, _frame(frames(1)[0], 1.0), state)
    assert video.frames_written == 3
    assert len(read_back(tmp_path / "run.mp4")[1]) == 3


def test_the_run_video_shows_the_target_while_exploring(tmp_path):
    """Before the first plan the tracked region and, given the goal, the target are drawn."""
    from uvs.interface.overlay import TARGET_COLOR

    layout = FeatureLayout.points([(W, H)], 1)
    goal = np.array([150.0, 100.0])
    corners = np.array([[40.0, 30.0], [80.0, 30.0], [80.0, 60.0], [40.0, 60.0]])
    state = TrackState(corners, corners.mean(axis=0), ok=True, score=1.0)
    shown = []
    for with_goal in (False, True):
        video = VideoRecorder(
            tmp_path / f"{with_goal}.mp4", layout, goal=goal if with_goal else None
        )
        video(0, _frame(np.zeros((H, W, 3), np.uint8), 0.0), state)
        video.close()
        _, images = read_back(tmp_path / f"{with_goal}.mp4")
        ring = images[0][88:113, 138:163].reshape(-1, 3).astype(int)
        shown.append(bool(np.any(np.abs(ring - TARGET_COLOR).max(axis=1) < 40)))
    assert shown == [False, True]
