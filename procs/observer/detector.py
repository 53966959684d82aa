"""Find tag36h11 tags in a grey image with Debian's AprilTag binding and
estimate each one's pose in the camera frame (tag_pose.estimate_tag_pose)
and in the world frame.

The binding (`apriltag.apriltag(family, threads=, decimate=, blur=,
refine_edges=, maxhamming=)`) returns per tag its id, hamming distance,
decision margin, centre and the corners lb, rb, rt, lt; it gives no pose.

Debian's binding raises "Unable to create N threads for detector" whenever
an image has no tags and errno happens to be EAGAIN, a value any earlier
non-blocking call leaves behind (LCM's sockets do), so errno is cleared
before each detect.
"""
import ctypes
from dataclasses import dataclass

import apriltag
import numpy as np

from chairlcm import tag_detection_t

from .tag_pose import estimate_tag_pose
from .transforms import RigidPose, quat_wxyz_of_matrix


@dataclass(frozen=True)
class DetectorConfig:
    decimate: float = 1.0       # quad detection on a 1/decimate image; decoding stays full-res
    threads: int = 1
    blur: float = 0.0
    refine_edges: bool = True
    max_hamming: int = 1        # corrected bits accepted (more means more false positives)
    min_margin: float = 10.0    # decision margins below this are treated as noise


def _errno_location():
    libc = ctypes.CDLL(None)
    fn = libc.__errno_location
    fn.restype = ctypes.POINTER(ctypes.c_int)
    return fn


_errno = _errno_location()  # this thread's errno, as the binding will read it


@dataclass(frozen=True)
class CameraTag:
    """One tag in one image: pose of the tag frame in the camera optical frame."""
    id: int
    margin: float
    hamming: int
    corners: np.ndarray        # (4, 2) px, lb rb rt lt
    R_cam: np.ndarray          # tag to camera
    t_cam: np.ndarray          # m, tag centre in the camera frame
    reprojection_px: float


class TagDetector:
    """The AprilTag detector plus pose estimation, for one camera or many."""

    def __init__(self, config: DetectorConfig = DetectorConfig()):
        self.config = config
        self._det = apriltag.apriltag("tag36h11", threads=config.threads, decimate=config.decimate,
                                      blur=config.blur, refine_edges=config.refine_edges,
                                      maxhamming=config.max_hamming)

    def find(self, gray: np.ndarray) -> list[dict]:
        """The binding's raw detections above min_margin."""
        _errno().contents.value = 0
        return [d for d in self._det.detect(gray) if d["margin"] >= self.config.min_margin]

    def detect(self, gray: np.ndarray, K: tuple, size_of, up=None) -> tuple[list[CameraTag], list[int]]:
        """Tags with their camera-frame poses, and the ids size_of(id) did not know (None).
        up: the world's up direction in the camera frame, to settle pose ambiguity."""
        tags, unknown = [], []
        for d in self.find(gray):
            size = size_of(d["id"])
            if size is None:
                unknown.append(int(d["id"]))
                continue
            corners = np.asarray(d["lb-rb-rt-lt"], float)
            R, t, err = estimate_tag_pose(corners, size, K, up)
            tags.append(CameraTag(int(d["id"]), float(d["margin"]), int(d["hamming"]), corners, R, t, err))
        return tags, unknown


def detection_msg(tag: CameraTag, tag_type: str, camera: str,
                  cam_to_body: RigidPose, body_to_world: RigidPose) -> tag_detection_t:
    """tag_detection_t with the tag's pose in the camera and world frames."""
    cam_to_world = body_to_world.compose(cam_to_body)
    msg = tag_detection_t()
    msg.id = tag.id
    msg.tag_type = tag_type
    msg.camera = camera
    msg.decision_margin = tag.margin
    msg.pos_camera = np.asarray(tag.t_cam, float).tolist()
    msg.orientation_camera = list(quat_wxyz_of_matrix(tag.R_cam))
    msg.pos_world = cam_to_world.apply(tag.t_cam).tolist()
    msg.orientation_world = list(quat_wxyz_of_matrix(cam_to_world.R @ tag.R_cam))
    return msg
