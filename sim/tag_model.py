"""Tag detections from geometry, for the `fast` and `kinematic` levels: what
the AprilTag observer would report, without rendering.

A tag is detected in a camera when (all tested on the chair's TRUE pose)
  - its four corners project inside the image (margin_px from the border),
  - it faces the camera within max_view_angle,
  - no wall or tall landmark cuts the sight lines to its corners,
  - and a draw succeeds with probability
        p = (1 - base_miss) / (1 + exp(-(L - edge50_px) / edge_scale_px)),  L >= min_edge_px
    where L is the shortest projected edge of its black square in pixels
    (so distance, viewing angle and resolution all act through L); below
    min_edge_px the detector never finds a tag, however many frames it gets.
Its pose in the camera frame gets the noise of corner localisation with
sigma_px pixels, propagated to first order through the pinhole model:
    lateral  sigma = lateral_gain * z * sigma_px / f
    depth    sigma = depth_gain * z * sigma_px / L       (z = f s / L)
    rotation sigma = rotation_gain * sigma_px / L        (rad, about each axis)
The gains and the detection curve are calibrated against `full` (rendered
images through the real detector) by benchmarks/sim_calibrate_tags.py,
which writes sim/tag_model.json; the defaults below are used without it.

pos_world and orientation_world are then formed from the ODOMETRY pose the
observer would use (procs.observer.detector.detection_msg), so odometry
drift shows in them exactly as it does for the real observer.
"""
from __future__ import annotations

import ctypes
import json
import math
import struct
from dataclasses import asdict, dataclass, fields
from functools import lru_cache
from pathlib import Path

import numpy as np

from chairlcm import tag_detection_list_t

from procs.observer.detector import CameraTag, detection_msg
from procs.observer.tag_pose import tag_corners

from . import raycast2d
from .cameras import Camera, body_to_world
from .native import load_library

CALIBRATION_PATH = Path(__file__).resolve().with_name("tag_model.json")


@dataclass(frozen=True)
class TagModelParams:
    edge50_px: float = 9.0          # shortest black-square edge at which half the tags are found
    edge_scale_px: float = 1.5      # width of that transition
    min_edge_px: float = 6.0        # never found below this (the logistic's tail would say a few %)
    base_miss: float = 0.02         # misses even of big, frontal tags
    max_view_angle_deg: float = 75.0
    margin_px: float = 2.0
    sigma_px: float = 0.5
    lateral_gain: float = 1.0
    depth_gain: float = 1.0
    rotation_gain: float = 1.0
    margin_per_px: float = 6.0      # decision margin proxy: this times L, at most 255

    @classmethod
    def load(cls, path: Path = CALIBRATION_PATH) -> "TagModelParams":
        if not path.exists():
            return cls()
        try:
            doc = json.loads(path.read_text())
            names = {f.name for f in fields(cls)}
            return cls(**{k: float(v) for k, v in doc.get("params", {}).items() if k in names})
        except (OSError, ValueError, TypeError) as exc:
            raise ValueError(f"{path}: bad tag model calibration: {exc}") from None

    def to_dict(self) -> dict:
        return asdict(self)


@dataclass(frozen=True)
class WorldTag:
    """A tag as the simulator placed it: centre (3,) and tag-to-world rotation."""
    id: int
    type: str
    size: float
    centre: np.ndarray
    R: np.ndarray

    @classmethod
    def facing(cls, tag_id: int, tag_type: str, size: float, centre, yaw: float) -> "WorldTag":
        """Tag frame as the observer's (procs/observer/tag_pose.py): x to the
        viewer's right, y down, z into the wall (-facing)."""
        f = np.array([np.cos(yaw), np.sin(yaw), 0.0])
        right = np.array([-np.sin(yaw), np.cos(yaw), 0.0])
        R = np.column_stack([right, [0.0, 0.0, -1.0], -f])
        return cls(int(tag_id), tag_type, float(size), np.asarray(centre, float), R)

    def corners(self) -> np.ndarray:
        """(4, 3) world corners of the black square, detector order lb rb rt lt."""
        return self.centre + tag_corners(self.size) @ self.R.T


@dataclass
class Sighting:
    """One geometric detection before noise: tag, camera and the true geometry."""
    tag: WorldTag
    camera: Camera
    edge_px: float
    p_detect: float
    t_cam: np.ndarray
    R_cam: np.ndarray
    corners_px: np.ndarray


class TagArray:
    """The world's tags as arrays, built once per world."""

    def __init__(self, tags: list[WorldTag]):
        self.tags = list(tags)
        # contiguous float64: the C loop reads them in place
        self.corners = np.ascontiguousarray(np.array([t.corners() for t in tags], float).reshape(-1, 4, 3))
        self.centres = np.ascontiguousarray(np.array([t.centre for t in tags], float).reshape(-1, 3))
        self.normals = np.ascontiguousarray(np.array([-t.R[:, 2] for t in tags], float).reshape(-1, 3))
        self.max_size = max((t.size for t in self.tags), default=0.0)
        self.rotations = np.ascontiguousarray(np.array([t.R for t in tags], float).reshape(-1, 3, 3))
        self.pointers = (self.corners.ctypes.data, self.centres.ctypes.data, self.normals.ctypes.data,
                         self.rotations.ctypes.data)

    def __len__(self) -> int:
        return len(self.tags)


class CameraRig:
    """The chair's cameras as arrays, built once: intrinsics, image sizes and
    mounts (optical frame -> body)."""

    def __init__(self, cameras: list[Camera]):
        self.cameras = list(cameras)
        self.K = np.array([c.K for c in cameras], float).reshape(-1, 4)       # fx, fy, cx, cy
        self.size = np.array([[c.width, c.height] for c in cameras], float).reshape(-1, 2)
        self.mount_R = np.array([c.mount.R for c in cameras], float).reshape(-1, 3, 3)
        self.mount_t = np.array([c.mount.t for c in cameras], float).reshape(-1, 3)
        self.max_fx = float(self.K[:, 0].max(initial=0.0))
        self.pointers = (self.mount_R.ctypes.data, self.mount_t.ctypes.data, self.K.ctypes.data, self.size.ctypes.data)

    def __len__(self) -> int:
        return len(self.cameras)


OUT_COLS = 23      # tag_model.c: pair index, L, p, corners' pixels (8), t_cam (3), R_cam (9)
SIGHT_MARGIN_M = 0.02   # sight lines end this short of the tag: its own wall


class _TagScene(ctypes.Structure):
    """tag_model.c's struct tag_scene."""
    _fields_ = [(name, ctypes.c_void_p) for name in ("corners", "centres", "normals", "rotations")] + [
        ("n", ctypes.c_int64), ("reach", ctypes.c_double)] + [
        (name, ctypes.c_void_p) for name in ("mount_R", "mount_t", "K", "size")] + [("ncam", ctypes.c_int64)] + [
        (name, ctypes.c_double) for name in ("cos_max_view", "margin", "edge50", "edge_scale", "base_miss",
                                             "min_edge")] + [
        ("occluders", ctypes.c_void_p), ("sight_margin", ctypes.c_double)]


@lru_cache(maxsize=1)
def _native():
    lib = load_library(Path(__file__).with_suffix(".c"), raycast2d.SOURCE)
    lib.tag_views.restype = ctypes.c_int64
    lib.tag_views.argtypes = [ctypes.c_void_p, ctypes.c_double, ctypes.c_double, ctypes.c_double, ctypes.c_void_p]
    return lib


class _Scene:
    """What tag_views reads, as its struct, and its output rows' buffer."""

    def __init__(self, tag_array: TagArray, rig: CameraRig, occluder, params: TagModelParams):
        n, ncam = len(tag_array), len(rig)
        # beyond f * size / min_edge_px no tag can be found
        reach = rig.max_fx * tag_array.max_size / max(params.min_edge_px, 1.0) + 1.0
        self.struct = _TagScene(*tag_array.pointers, n, reach, *rig.pointers, ncam,
                                math.cos(math.radians(params.max_view_angle_deg)), params.margin_px,
                                params.edge50_px, params.edge_scale_px, params.base_miss, params.min_edge_px,
                                occluder.pointer, SIGHT_MARGIN_M)
        self.pointer = ctypes.addressof(self.struct)
        self.views = np.empty((ncam * n, OUT_COLS))
        self.views_pointer = self.views.ctypes.data
        self.arrays = (tag_array, rig, occluder)      # the struct points into them


@lru_cache(maxsize=8)
def _scene(tag_array: TagArray, rig: CameraRig, occluder, params: TagModelParams) -> _Scene:
    return _Scene(tag_array, rig, occluder, params)


def sightings(tag_array: TagArray, rig: CameraRig, chair_pose, occluder,
              params: TagModelParams) -> list[Sighting]:
    """Every tag each camera could see from the chair's true pose, with its
    detection probability, in (camera, tag) order; occluder is the
    SegmentCaster of the walls and tall landmarks at the cameras' height.
    The whole test is one C loop (tag_model.c): in numpy, a frame set's
    few dozen calls on a few dozen tags cost ten times more."""
    n, ncam = len(tag_array), len(rig)
    if not n or not ncam:
        return []
    x, y, yaw = map(float, chair_pose)
    scene = _scene(tag_array, rig, occluder, params)
    count = _native().tag_views(scene.pointer, x, y, yaw, scene.views_pointer)
    # rows by Python ints: indexing with numpy's integers took numpy's slow path
    return [Sighting(tag_array.tags[i % n], rig.cameras[i // n], *row[1:3].tolist(),
                     row[11:14], row[14:23].reshape(3, 3), row[3:11].reshape(4, 2))
            for row in scene.views[:count].copy() for i in (int(row[0]),)]


def _small_rotation(w) -> np.ndarray:
    """Rotation matrix of the rotation vector w (rad), by Rodrigues' formula:
    I + sin(th) K + (1 - cos(th)) K^2, K the cross-product matrix of w / th
    (scalar arithmetic: three numbers, a frame set's hot path)."""
    wx, wy, wz = (float(v) for v in w)
    th = math.sqrt(wx * wx + wy * wy + wz * wz)
    if th < 1e-12:
        return np.eye(3)
    x, y, z = wx / th, wy / th, wz / th
    s, c = math.sin(th), 1.0 - math.cos(th)
    return np.array([[1 - c * (y * y + z * z), c * x * y - s * z, c * x * z + s * y],
                     [c * x * y + s * z, 1 - c * (x * x + z * z), c * y * z - s * x],
                     [c * x * z - s * y, c * y * z + s * x, 1 - c * (x * x + y * y)]])


def noisy_camera_tag(s: Sighting, params: TagModelParams, rng: np.random.Generator) -> CameraTag:
    """The sighting as the observer's detector would report it (eqs. above)."""
    f = s.camera.fx
    z = float(s.t_cam[2])
    lat = params.lateral_gain * z * params.sigma_px / f
    dep = params.depth_gain * z * params.sigma_px / s.edge_px
    rot = params.rotation_gain * params.sigma_px / s.edge_px
    # the 3 + 3 + 8 draws in one call: rng.normal(0, scale) is scale times the standard draw, in order
    e = rng.standard_normal(14)
    t = s.t_cam + e[:3] * np.array([lat, lat, dep])
    R = _small_rotation(rot * e[3:6]) @ s.R_cam
    corners = s.corners_px + params.sigma_px * e[6:].reshape(4, 2)
    margin = min(255.0, params.margin_per_px * s.edge_px)
    return CameraTag(s.tag.id, margin, 0, corners, R, t, params.sigma_px)


def detect(tag_array: TagArray, rig: CameraRig, chair_pose_true, odom_pose, occluder, params: TagModelParams,
           rng: np.random.Generator) -> list:
    """tag_detection_t messages for one frame set: sightings from the true
    pose, misses drawn, noise added, world poses from the odometry pose."""
    odom = None
    out = []
    for s in sightings(tag_array, rig, chair_pose_true, occluder, params):
        if rng.random() >= s.p_detect:
            continue
        if odom is None:                 # built only when needed: most frame sets see no tag
            odom = body_to_world(odom_pose)
        out.append(detection_msg(noisy_camera_tag(s, params, rng), s.tag.type, s.camera.channel,
                                 s.camera.mount, odom))
    return out



_LIST_HEAD = struct.Struct(">8sqI")          # fingerprint, utime, source's length
_LIST_POSE = struct.Struct(">3di")           # chair_pose, ndetections
_ID_TYPE = struct.Struct(">iI")              # id, tag_type's length
_LENGTH = struct.Struct(">I")
_VALUES = struct.Struct(">15d")              # decision_margin, pos_camera, orientation_camera, pos_world, ..._world


def encode_detections(utime: int, source: str, chair_pose, detections) -> bytes:
    """tag_detection_list_t of a frame set (tag_detection_t messages),
    byte for byte what its encode() gives (test), in one struct per part:
    lcm-gen writes each field into a BytesIO, a dozen writes a detection,
    and that cost more than a frame set with nothing in view."""
    src = source.encode("utf-8")
    parts = [_LIST_HEAD.pack(tag_detection_list_t._get_packed_fingerprint(), utime, len(src) + 1), src, b"\0",
             _LIST_POSE.pack(*chair_pose[:3], len(detections))]
    for d in detections:
        tag_type, camera = d.tag_type.encode("utf-8"), d.camera.encode("utf-8")
        parts += [_ID_TYPE.pack(d.id, len(tag_type) + 1), tag_type, b"\0", _LENGTH.pack(len(camera) + 1), camera,
                  b"\0", _VALUES.pack(d.decision_margin, *d.pos_camera[:3], *d.orientation_camera[:4],
                                       *d.pos_world[:3], *d.orientation_world[:4])]
    return b"".join(parts)
