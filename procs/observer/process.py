"""The observer process: wires channels to the detector and the region tracker.

Two input modes, one region logic:
  images      CAMERA_LEFT/CENTER/RIGHT + POSE (+ LIDAR_*): detect tags, publish
              TAG_DETECTIONS and REGION_OBSERVATION for each frame set;
  detections  TAG_DETECTIONS from the `fast`/`kinematic` simulator + POSE
              (+ LIDAR_*): publish REGION_OBSERVATION only.
"""
import numpy as np

from chairlcm import region_observation_t, region_sighting_t, tag_detection_list_t

from .. import channels
from ..runtime import Process
from ..vocab import TagRegistry, default_registry
from .detector import DetectorConfig, TagDetector, detection_msg
from .images import BadImage, to_gray
from .regions import RegionParams, RegionTracker, WallMemory, wall_features
from .tag_pose import face_normal_xy
from .transforms import PoseHistory, RigidPose, scan_in_world

MODES = ("images", "detections")
#: the simulator publishes camera images only at full fidelity (DESIGN.md);
#: below it, tag detections computed from geometry
MODE_OF_FIDELITY = {"full": "images", "fast": "detections", "kinematic": "detections"}


class _FrameSet:
    """Detections of the images taken at one instant (within the grouping tolerance)."""

    def __init__(self, utime: int, body):
        self.utime = utime
        self.body = body            # the chair's pose at utime (body to local)
        self.cameras: set[str] = set()
        self.detections = []


class Observer(Process):
    """AprilTag region observer: tag detections and region observations."""
    name = "observer"

    def __init__(self, bus, clock, mode: str = "images", registry: TagRegistry | None = None,
                 detector: DetectorConfig = DetectorConfig(), region: RegionParams = RegionParams(),
                 cameras=channels.CAMERAS, group_tolerance_s: float = 0.05, max_lag_s: float = 0.5,
                 lidar_max_range: float = 29.9, lidar_period_s: float = 0.24, name: str | None = None):
        super().__init__(bus, clock, name=name)
        if mode not in MODES:
            raise ValueError(f"observer mode must be one of {MODES}, not {mode!r}")
        self.mode = mode
        self.registry = registry or default_registry()
        self.cameras = tuple(cameras)
        self.group_tolerance_us = int(group_tolerance_s * 1e6)
        self.max_lag_us = int(max_lag_s * 1e6)
        self.lidar_max_range = lidar_max_range
        self.lidar_period_us = int(lidar_period_s * 1e6)
        self.last_scan_us: dict[str, int] = {}
        self.poses = PoseHistory()
        self.tracker = RegionTracker(region)
        self.detector = TagDetector(detector) if mode == "images" else None
        self.walls = WallMemory()
        self.pending: _FrameSet | None = None
        self.last_set_utime = -1
        self.counts = {"frames": 0, "frame_sets": 0, "bad_images": 0, "stale_images": 0,
                       "no_pose": 0, "unknown_ids": 0}
        self.unknown_ids: set[int] = set()

        self.subscribe(channels.POSE, self.on_pose)
        for lidar in channels.LIDARS:
            self.subscribe(lidar, self.on_lidar)
        if mode == "images":
            for cam in self.cameras:
                self.subscribe(cam, self.on_image)
            self.every(0.1, self.flush_if_old, name="flush")
        else:
            self.subscribe(channels.TAG_DETECTIONS, self.on_detections)

    # -- options -------------------------------------------------------------
    @classmethod
    def add_arguments(cls, parser):
        parser.add_argument("--mode", choices=MODES, default="images",
                            help="images: detect tags in CAMERA_*; detections: use the fast simulator's TAG_DETECTIONS")
        parser.add_argument("--tags", default=None, help="tag registry (default deploy/tags.yaml)")
        parser.add_argument("--decimate", type=float, default=DetectorConfig.decimate,
                            help="AprilTag quad decimation (default %(default)s)")
        parser.add_argument("--threads", type=int, default=DetectorConfig.threads,
                            help="AprilTag detector threads (default %(default)s)")
        parser.add_argument("--half-gap", type=float, default=RegionParams.half_gap,
                            help="m: doorways up to twice this wide separate regions (default %(default)s)")
        parser.add_argument("--max-lag", type=float, default=0.5,
                            help="s: skip images older than this on arrival, to keep up (default %(default)s)")

    @classmethod
    def from_args(cls, bus, clock, args):
        return cls(bus, clock, mode=args.mode,
                   registry=TagRegistry.load(args.tags) if args.tags else None,
                   detector=DetectorConfig(decimate=args.decimate, threads=args.threads),
                   region=RegionParams(half_gap=args.half_gap), max_lag_s=args.max_lag, name=args.name)

    # -- inputs --------------------------------------------------------------
    def on_pose(self, _chan, msg) -> None:
        self.poses.add(msg.utime, msg.pos, msg.orientation, msg.vel)

    def on_lidar(self, chan, msg) -> None:
        # barriers are fixed in the world and kept for a second: four scans a second per
        # LIDAR keep them current (a 40 Hz scanner's every scan would be wasted work)
        if msg.utime - self.last_scan_us.get(chan, -10 ** 18) < self.lidar_period_us:
            return
        pose = self.poses.at(msg.utime)
        if pose is None:
            return
        pts, valid, origin = scan_in_world(msg.ranges, msg.rad0, msg.radstep, msg.mount, pose,
                                           self.lidar_max_range)
        self.last_scan_us[chan] = msg.utime
        self.walls.add(chan, msg.utime, wall_features(pts, valid, origin, msg.radstep, self.tracker.params))

    def on_image(self, chan, img) -> None:
        self.counts["frames"] += 1
        if img.utime <= self.last_set_utime or self.clock.now_us() - img.utime > self.max_lag_us:
            self.counts["stale_images"] += 1
            return
        try:
            gray = to_gray(img)
        except BadImage as exc:
            self.counts["bad_images"] += 1
            self.bus.report_error(chan, f"image skipped: {exc}")
            return
        if self.pending is not None and img.utime - self.pending.utime > self.group_tolerance_us:
            self.flush()
        body = self.poses.at(img.utime)
        if body is None:
            self.counts["no_pose"] += 1
            return
        if self.pending is None:
            self.pending = _FrameSet(img.utime, body)
        cam = RigidPose.from_quat(img.cam_pos, img.cam_orientation)
        up = (body.R @ cam.R).T @ np.array([0.0, 0.0, 1.0])
        tags, unknown = self.detector.detect(gray, (img.fx, img.fy, img.cx, img.cy), self._size_of, up)
        self._report_unknown(unknown)
        self.pending.detections += [detection_msg(t, self.registry.get(t.id).type, chan, cam, body)
                                    for t in tags]
        self.pending.cameras.add(chan)
        if self.pending.cameras >= set(self.cameras):
            self.flush()

    def on_detections(self, _chan, msg) -> None:
        known = [d for d in msg.detections if self.registry.get(d.id) is not None]
        self._report_unknown([d.id for d in msg.detections if self.registry.get(d.id) is None])
        self.observe(msg.utime, self._chair_xy(msg.utime, msg.chair_pose), known)

    # -- frame sets ----------------------------------------------------------
    def flush_if_old(self) -> None:
        """A set whose last camera never comes (dropped frame) goes out anyway."""
        if self.pending is not None and self.clock.now_us() - self.pending.utime > 2 * self.group_tolerance_us:
            self.flush()

    def flush(self) -> None:
        fs, self.pending = self.pending, None
        if fs is None:
            return
        self.last_set_utime = fs.utime
        body = fs.body
        msg = tag_detection_list_t()
        msg.utime = fs.utime
        msg.source = "apriltag"
        msg.chair_pose = [float(body.t[0]), float(body.t[1]), float(np.arctan2(body.R[1, 0], body.R[0, 0]))]
        msg.detections = fs.detections
        msg.ndetections = len(fs.detections)
        self.publish(channels.TAG_DETECTIONS, msg)
        self.observe(fs.utime, body.t[:2], fs.detections)

    def observe(self, utime: int, chair_xy, detections) -> None:
        """The region logic on one frame set's detections (either mode)."""
        self.counts["frame_sets"] += 1
        sightings = [(d.id, d.tag_type, d.pos_world, face_normal_xy(d.orientation_world)) for d in detections
                     if self.registry.get(d.id).kind == "region"]
        est = self.tracker.update(utime, chair_xy, sightings, self.walls.features())
        out = region_observation_t()
        out.utime = utime
        out.region_type = est.region_type
        out.transition = est.transition
        out.confidence = est.confidence
        out.tag_ids = est.support
        out.ntags = len(est.support)
        out.seen = [_sighting(t) for t in est.seen]
        out.nseen = len(out.seen)
        self.publish(channels.REGION_OBSERVATION, out)

    # -- helpers -------------------------------------------------------------
    def _size_of(self, tag_id: int):
        info = self.registry.get(tag_id)
        return None if info is None else info.size

    def _report_unknown(self, ids) -> None:
        for tag_id in ids:
            if tag_id not in self.unknown_ids:
                self.unknown_ids.add(tag_id)
                self.counts["unknown_ids"] += 1
                self.bus.report_error("tags", f"tag id {tag_id} is not in {self.registry.source}; ignored")

    def _chair_xy(self, utime: int, chair_pose) -> np.ndarray:
        """POSE at utime (the frame the LIDAR walls are in), else the message's own pose."""
        body = self.poses.at(utime)
        return body.t[:2] if body is not None else np.asarray(chair_pose[:2], float)

    def status(self):
        msg = super().status()
        msg.errors = list(msg.errors) + [" ".join(f"{k}={v}" for k, v in self.counts.items())]
        msg.nerrors = len(msg.errors)
        return msg


def _sighting(t) -> region_sighting_t:
    s = region_sighting_t()
    s.region_type = t.type
    s.tag_id = t.id
    s.pos = [float(v) for v in t.pos]
    return s
