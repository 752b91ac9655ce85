"""RealSense `.bag` recordings (librealsense's ROS1 bag layout), as depth in mm with the colour
registered to it and the calibration the file holds.

    rec = open_bag("walk.bag")           # reader "auto": pyrealsense2 if it imports, else rosbags
    rec.calibration                      # depth scale, depth/colour intrinsics, colour-from-depth
    for f in rec.frames():               # BagFrame: depth_mm (H, W) uint16, color (H, W, 3) | None
        ...

Nothing here is a constant of a camera: the depth scale (metres per depth unit; 1/8 mm on an
SR300, 1 mm by default on a D4xx), both cameras' intrinsics and the colour-from-depth extrinsic
are read from the file (`/device_0/sensor_N/option/Depth_Units/value`, `.../<Stream>_0/info/
camera_info`, `.../<Stream>_0/tf/0`).

Two readers of the same topics:

- "pyrealsense2" (preferred when the package imports): librealsense's own playback; the colour is
  registered to depth with `rs.align(rs.stream.depth)`, which also undoes the lens distortion the
  file records.
- "rosbags" (pure Python, no device library): the messages are decoded here and the colour is
  registered with the toolkit's pinhole registration (`generator.sensor.color.register_to_depth`,
  occluded colour pixels black); lens distortion is ignored (RealSense depth streams have none,
  colour streams little).

Errors (`BagError`) name the file: a file that is not a bag or whose index is damaged (a recording
that ended without closing the file), missing streams or calibration, a frame whose data does not
fill its image.
"""

from __future__ import annotations

import re
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from generator.dataset.calibration import Intrinsics

READERS = ("auto", "pyrealsense2", "rosbags")
DEPTH_ENCODINGS = {"mono16": np.uint16, "16UC1": np.uint16, "z16": np.uint16}
COLOR_ENCODINGS = {"rgb8": (3, False), "bgr8": (3, True), "rgba8": (4, False), "bgra8": (4, True)}
STREAM_INFO_MSG = "uint32 fps\nstring encoding\nbool is_recommended\n"
"""realsense_msgs/StreamInfo (librealsense's own message, not in the ROS type stores)."""
_STREAM_RE = re.compile(r"^/device_0/sensor_(\d+)/(Depth|Color)_0/")


DRAIN_MS = 1000
"""How long reading goes on after playback has stopped, for framesets still in the pipeline."""


class BagError(ValueError):
    """A recording that cannot be read; the message names the file."""


@dataclass(frozen=True)
class BagCalibration:
    """What the file says about its cameras."""

    depth_scale: float
    """Metres per depth unit."""
    depth: Intrinsics
    color: Intrinsics | None
    color_from_depth: np.ndarray
    """(4, 4) float64: X_color = T X_depth (metres); identity when there is no colour stream."""

    def rig(self):
        """The `generator.dataset.calibration.Rig` of these cameras (needs a colour stream)."""
        from generator.dataset.calibration import Rig

        T = self.color_from_depth
        return Rig(self.depth, self.color, tuple(map(tuple, T[:3, :3])), tuple(T[:3, 3]))


@dataclass
class BagFrame:
    index: int
    """0, 1, ... in the order of the depth frames."""
    time_s: float
    """The frame's time in the recording (s)."""
    depth_mm: np.ndarray
    """(H, W) uint16 millimetres, 0 = invalid."""
    color: np.ndarray | None
    """(H, W, 3) uint8 RGB registered to the depth image (black where unseen), or None."""


def units_to_mm(raw: np.ndarray, depth_scale: float) -> np.ndarray:
    """(H, W) raw depth units -> (H, W) uint16 mm (rounded; 0 stays 0, beyond 65.535 m -> 0)."""
    mm = np.rint(raw.astype(np.float64) * (depth_scale * 1000.0))
    return np.where(mm <= 65535, mm, 0).astype(np.uint16)


def import_pyrealsense2():
    """`pyrealsense2`, or None when it is not installed or cannot load.

    Its wheel links libusb-1.0 without shipping it; where the system has none, the copy of the
    `libusb-package` wheel is loaded first (the dynamic linker then resolves the soname to it)."""
    try:
        import pyrealsense2 as rs

        return rs
    except ImportError:
        pass
    try:
        import ctypes

        import libusb_package

        ctypes.CDLL(str(Path(libusb_package.__file__).parent / "libusb-1.0.so"), mode=ctypes.RTLD_GLOBAL)
        import pyrealsense2 as rs

        return rs
    except (ImportError, OSError):
        return None


def open_bag(path: str | Path, reader: str = "auto") -> BagRecording:
    """Open a recording with `reader` (READERS); BagError naming the file when it cannot be read."""
    path = Path(path)
    if reader not in READERS:
        raise ValueError(f"bag reader must be one of {', '.join(READERS)}; got {reader!r}")
    if not path.is_file():
        raise BagError(f"{path}: not found")
    if reader in ("auto", "pyrealsense2"):
        rs = import_pyrealsense2()
        if rs is not None:
            return _RealSenseRecording(path, rs)
        if reader == "pyrealsense2":
            raise BagError(
                f"{path}: the pyrealsense2 reader needs pyrealsense2: pip install 'synthhands[sensors]'"
            )
    try:
        import rosbags  # noqa: F401
    except ImportError:
        raise BagError(
            f"{path}: reading .bag files needs pyrealsense2 or rosbags: pip install 'synthhands[sensors]'"
        ) from None
    return _RosbagsRecording(path)


class BagRecording:
    """A readable recording: `path`, `reader` (its name), `calibration`, `frames()`."""

    path: Path
    reader: str
    calibration: BagCalibration

    def frames(self) -> Iterator[BagFrame]:
        raise NotImplementedError


# ---- pyrealsense2 -----------------------------------------------------------------------------


def _rs_intrinsics(profile) -> Intrinsics:
    i = profile.as_video_stream_profile().get_intrinsics()
    return Intrinsics(i.fx, i.fy, i.ppx, i.ppy, i.width, i.height)


def _rs_extrinsic(from_profile, to_profile) -> np.ndarray:
    """(4, 4): X_to = T X_from (librealsense stores the rotation column-major)."""
    e = from_profile.get_extrinsics_to(to_profile)
    T = np.eye(4)
    T[:3, :3] = np.asarray(e.rotation, np.float64).reshape(3, 3, order="F")
    T[:3, 3] = e.translation
    return T


class _RealSenseRecording(BagRecording):
    """librealsense's playback. Its playback device is known to crash now and then when pipelines
    are started and stopped in quick succession (librealsense issues 2178, 4897, 9148), so the
    calibration is read from the loaded device without streaming, each `frames()` runs one
    pipeline, and no reference to a device, sensor or profile outlives the pipeline's stop."""

    reader = "pyrealsense2"

    def __init__(self, path: Path, rs, timeout_ms: int = 2000):
        self.path, self.rs, self.timeout_ms = path, rs, timeout_ms
        ctx = rs.context()
        try:
            device = ctx.load_device(str(path))
        except RuntimeError as err:
            raise BagError(
                f"{path}: not a readable RealSense recording (damaged or cut short?): {err}"
            ) from None
        try:
            self.calibration = self._calibration(device)
        finally:
            del device
            ctx.unload_device(str(path))

    def _calibration(self, device) -> BagCalibration:
        rs = self.rs
        profiles = [p for s in device.query_sensors() for p in s.get_stream_profiles()]
        depth_p = next((p for p in profiles if p.stream_type() == rs.stream.depth), None)
        color_p = next((p for p in profiles if p.stream_type() == rs.stream.color), None)
        if depth_p is None:
            raise BagError(f"{self.path}: the recording has no depth stream")
        try:
            scale = float(device.first_depth_sensor().get_depth_scale())
        except RuntimeError as err:
            raise BagError(f"{self.path}: no depth scale (Depth Units) in the recording: {err}") from None
        color, T = None, np.eye(4)
        if color_p is not None:
            color = _rs_intrinsics(color_p)
            try:
                T = _rs_extrinsic(depth_p, color_p)
            except RuntimeError as err:
                raise BagError(f"{self.path}: no colour-from-depth extrinsic: {err}") from None
        return BagCalibration(scale, _rs_intrinsics(depth_p), color, T)

    def _start(self):
        rs = self.rs
        pipe, cfg = rs.pipeline(), rs.config()
        try:
            cfg.enable_device_from_file(str(self.path), repeat_playback=False)
            # The device the pipeline will start, set up before any frame is read: not real time
            # (the pipeline's queue then waits for us, no drops) and paused, because a playback
            # that runs while the pipeline starts its sensors one by one loses the first frameset
            # now and then (frame 0 missing in 4 of 200 reads with 3 busy loops beside; 0 of 200 so).
            before = cfg.resolve(rs.pipeline_wrapper(pipe)).get_device().as_playback()
            before.set_real_time(False)
            before.pause()
            del before
            profile = pipe.start(cfg)
        except RuntimeError as err:
            raise BagError(
                f"{self.path}: not a readable RealSense recording (damaged or cut short?): {err}"
            ) from None
        playback = profile.get_device().as_playback()
        playback.resume()
        return pipe, playback

    def _next(self, pipe, playback, n: int):
        """The next frameset, or None at the end of the file (playback stopped and nothing more
        for `DRAIN_MS`, or no frame for `timeout_ms`), polled in short waits. Playback stops when
        it has read the file, which can be before the pipeline has handed out its last framesets
        (seen on a loaded machine: the last frame lost), so the end waits for the queue to drain."""
        waited = stopped = 0
        while True:
            try:
                ok, frames = pipe.try_wait_for_frames(100)
            except RuntimeError as err:
                raise BagError(f"{self.path}: recording ends early after {n} frames: {err}") from None
            if ok:
                return frames
            waited += 100
            if playback.current_status() == self.rs.playback_status.stopped:
                stopped += 100
                if stopped >= DRAIN_MS:
                    return None
            elif waited >= self.timeout_ms:
                return None

    def _color(self, c) -> np.ndarray | None:
        if not c:
            return None
        fmt = str(c.profile.format()).rsplit(".", 1)[-1]
        if fmt not in COLOR_ENCODINGS:
            raise BagError(f"{self.path}: colour format {fmt} is not one of {', '.join(COLOR_ENCODINGS)}")
        channels, bgr = COLOR_ENCODINGS[fmt]
        img = _checked(self.path, "colour", c)[..., :channels][..., :3]
        # a copy: the array views librealsense's frame buffer, which is reused once the frame goes
        return np.array(img[..., ::-1] if bgr else img, np.uint8, order="C", copy=True)

    def frames(self) -> Iterator[BagFrame]:
        pipe, playback = self._start()
        align = self.rs.align(self.rs.stream.depth)  # colour resampled into the depth camera
        n = 0
        frames = raw_depth = d = None
        try:
            while True:
                frames = self._next(pipe, playback, n)
                if frames is None:
                    return
                raw_depth = frames.get_depth_frame()
                if not raw_depth:
                    continue
                _checked(self.path, "depth", raw_depth)  # before align reads past a short frame
                has_color = bool(frames.get_color_frame()) and self.calibration.color is not None
                if has_color:
                    _checked(self.path, "colour", frames.get_color_frame())
                    frames = align.process(frames)
                d = frames.get_depth_frame()
                depth = units_to_mm(np.asanyarray(d.get_data()), self.calibration.depth_scale)
                color = self._color(frames.get_color_frame()) if has_color else None
                time_s = d.get_timestamp() / 1000.0
                frames = raw_depth = d = None  # librealsense frames go back before the consumer runs
                yield BagFrame(n, time_s, depth, color)
                n += 1
        finally:
            frames = raw_depth = d = playback = None
            pipe.stop()


def _checked(path: Path, what: str, frame) -> np.ndarray:
    """The frame's pixels as an array, after checking that its buffer fills width x height.

    librealsense hands out a recorded frame's bytes as they are: an image message shorter than
    its size says would be read past its end."""
    v = frame.as_video_frame()
    w, h, bpp = v.get_width(), v.get_height(), v.get_bytes_per_pixel()
    if v.get_data_size() < w * h * bpp:
        raise BagError(
            f"{path}: {what} frame {frame.get_frame_number()} holds {v.get_data_size()} bytes, "
            f"{w}x{h} at {bpp} bytes per pixel needs {w * h * bpp}"
        )
    return np.asanyarray(v.get_data())


# ---- rosbags ----------------------------------------------------------------------------------


def _typestore():
    from rosbags.typesys import Stores, get_types_from_msg, get_typestore

    store = get_typestore(Stores.ROS1_NOETIC)
    store.register(get_types_from_msg(STREAM_INFO_MSG, "realsense_msgs/msg/StreamInfo"))
    return store


def _quat_to_matrix(q) -> np.ndarray:
    x, y, z, w = q.x, q.y, q.z, q.w
    n = np.sqrt(x * x + y * y + z * z + w * w) or 1.0
    x, y, z, w = x / n, y / n, z / n, w / n
    return np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
            [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
            [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
        ]
    )


class _RosbagsRecording(BagRecording):
    """The same topics read with rosbags: static messages once, image messages in time order."""

    reader = "rosbags"

    def __init__(self, path: Path):
        from rosbags.rosbag1 import Reader, ReaderError

        self.path, self.store = path, _typestore()
        self._Reader, self._ReaderError = Reader, ReaderError
        with self._open() as bag:
            self._topics = {c.topic: c for c in bag.connections}
            self._streams = self._find_streams()
            self.calibration = self._calibration(bag)

    @contextmanager
    def _open(self):
        bag = self._Reader(self.path)
        try:
            bag.open()
        except self._ReaderError as err:
            raise BagError(
                f"{self.path}: not a readable bag (damaged or truncated recording?): {err}"
            ) from None
        try:
            yield bag
        finally:
            bag.close()

    def _find_streams(self) -> dict[str, str]:
        """{"Depth": "/device_0/sensor_N/Depth_0", "Color": ...} of the streams with image data."""
        streams = {}
        for topic in self._topics:
            m = _STREAM_RE.match(topic)
            if m and topic.endswith("/image/data"):
                streams[m.group(2)] = topic[: -len("/image/data")]
        if "Depth" not in streams:
            raise BagError(f"{self.path}: no depth stream (/device_0/sensor_N/Depth_0/image/data)")
        return streams

    def _messages(self, bag, topics: list[str]):
        conns = [self._topics[t] for t in topics if t in self._topics]
        try:
            for conn, t, raw in bag.messages(connections=conns):
                yield conn.topic, t, self.store.deserialize_ros1(raw, conn.msgtype)
        except self._ReaderError as err:
            raise BagError(f"{self.path}: damaged recording: {err}") from None

    def _first(self, bag, topic: str, what: str):
        for _, _, msg in self._messages(bag, [topic]):
            return msg
        raise BagError(f"{self.path}: no {what} ({topic})")

    def _intrinsics(self, bag, stream: str) -> Intrinsics:
        info = self._first(bag, f"{stream}/info/camera_info", "camera_info")
        K = np.asarray(info.K, np.float64)
        return Intrinsics(K[0], K[4], K[2], K[5], int(info.width), int(info.height))

    def _depth_scale(self, bag) -> float:
        sensor = self._streams["Depth"].rsplit("/", 1)[0]
        # file format 3 and later: one Float32 topic per option (spaces in its name as '_')
        for name in ("Depth_Units", "Depth Units"):
            topic = f"{sensor}/option/{name}/value"
            if topic in self._topics:
                return float(self._first(bag, topic, "depth scale").data)
        # format 2: KeyValue properties of the sensor
        for _, _, kv in self._messages(bag, [f"{sensor}/property"]):
            if kv.key == "Depth Units":
                return float(kv.value)
        raise BagError(f"{self.path}: no depth scale ({sensor}/option/Depth_Units/value)")

    def _extrinsic_to_reference(self, bag, stream: str) -> np.ndarray | None:
        """(4, 4) X_stream = T X_reference from the stream's tf/0, None when it has none."""
        topic = f"{stream}/tf/0"
        if topic not in self._topics:
            return None
        tf = self._first(bag, topic, "extrinsic")
        T = np.eye(4)
        T[:3, :3] = _quat_to_matrix(tf.rotation)
        T[:3, 3] = (tf.translation.x, tf.translation.y, tf.translation.z)
        return T

    def _calibration(self, bag) -> BagCalibration:
        depth = self._intrinsics(bag, self._streams["Depth"])
        scale = self._depth_scale(bag)
        if "Color" not in self._streams:
            return BagCalibration(scale, depth, None, np.eye(4))
        color = self._intrinsics(bag, self._streams["Color"])
        c_ref = self._extrinsic_to_reference(bag, self._streams["Color"])
        if c_ref is None:
            raise BagError(f"{self.path}: no colour extrinsic ({self._streams['Color']}/tf/0)")
        d_ref = self._extrinsic_to_reference(bag, self._streams["Depth"])
        T = c_ref if d_ref is None else c_ref @ np.linalg.inv(d_ref)
        return BagCalibration(scale, depth, color, T)

    def _image(self, msg, label: str, depth: bool) -> np.ndarray:
        """An Image message -> (H, W) uint16 or (H, W, 3) uint8 RGB; BagError when it is short."""
        enc = msg.encoding
        table = DEPTH_ENCODINGS if depth else COLOR_ENCODINGS
        if enc not in table:
            raise BagError(f"{self.path}: {'depth' if depth else 'colour'} encoding {enc!r} is not one "
                           f"of {', '.join(table)}")  # fmt: skip
        h, w, step = int(msg.height), int(msg.width), int(msg.step)
        itemsize, channels = (2, 1) if depth else (1, table[enc][0])
        data = np.asarray(msg.data, np.uint8)
        if step < w * itemsize * channels or data.size < h * step:
            raise BagError(
                f"{self.path}: {'depth' if depth else 'colour'} {label} holds "
                f"{data.size} bytes, {w}x{h} with a {step}-byte row needs {h * step}"
            )
        rows = data[: h * step].reshape(h, step)[:, : w * itemsize * channels]
        if depth:
            dt = np.dtype(">u2" if msg.is_bigendian else "<u2")
            return rows.copy().view(dt).astype(np.uint16).reshape(h, w)
        img = rows.reshape(h, w, channels)[..., :3]
        return np.ascontiguousarray(img[..., ::-1] if table[enc][1] else img)

    def _register(self, depth_mm: np.ndarray, color: np.ndarray) -> np.ndarray:
        from generator.sensor.color import color_view_depth, register_to_depth

        rig = self.calibration.rig()
        z = depth_mm.astype(np.float32) * np.float32(0.001)
        return register_to_depth(color, color_view_depth(z, rig), z, rig)

    def _pairs(self, bag) -> Iterator[tuple[int, object, object | None]]:
        """(time ns, depth message, colour message or None): each depth frame with the colour frame
        nearest in time, within half a frame period (33 ms recordings: 16.7 ms)."""
        depth_t = f"{self._streams['Depth']}/image/data"
        color_t = f"{self._streams['Color']}/image/data" if "Color" in self._streams else None
        tol = 10**9 // 60
        pending = last_color = None  # (t, msg)
        for topic, t, msg in self._messages(bag, [depth_t] + ([color_t] if color_t else [])):
            if topic == color_t:
                if pending is not None and abs(t - pending[0]) <= tol:
                    yield pending[0], pending[1], msg
                    pending = None
                last_color = (t, msg)
                continue
            if pending is not None:
                yield pending[0], pending[1], None
            if last_color is not None and abs(t - last_color[0]) <= tol:
                yield t, msg, last_color[1]
                pending = None
            else:
                pending = (t, msg)
        if pending is not None:
            yield pending[0], pending[1], None

    def frames(self) -> Iterator[BagFrame]:
        with self._open() as bag:
            for n, (t, dmsg, cmsg) in enumerate(self._pairs(bag)):
                label = f"frame {n} ({t / 1e9:.3f} s)"
                depth = units_to_mm(self._image(dmsg, label, True), self.calibration.depth_scale)
                color = None
                if cmsg is not None and self.calibration.color is not None:
                    color = self._register(depth, self._image(cmsg, label, False))
                yield BagFrame(n, t / 1e9, depth, color)
