"""The simulator's fast paths decide exactly as their plain definitions:
the 2D caster (C, with its culls) against every beam crossed with every
segment, its sight-line test against every segment, the floor
grid's one-point distance against the array one (and the slope bound the
kinematic chair relies on), and the kinematic chair's bounded collision
checks against evaluating the footprint at every step; a published scan
(noise and clamps in C, ranges packed by numpy) against numpy's
whole-array definition and lcm-gen's encoding, bit for bit; the
composition's CAN bus against python-can's virtual bus, its message
queue against memq://; poses packed in one struct against pose_t's
encoding."""
import math
from dataclasses import replace

import can
import lcm
import numpy as np
import pytest

from procs.chairspec import load_chair_spec
from procs.geometry import points_in_polygon, wrap_angle
from procs.runtime.composed import LocalLCM
from sim.compose import CompositionCanBus
from sim.floorgrid import build_grid
from sim.kinematic import LIPSCHITZ, KinematicChair
from chairlcm import planar_lidar_t
from drivers.can_motor.driver import encode_pose, pose_message
from sim.lidar import encode_scan, lidars_from_spec, scan
from sim.raycast2d import SegmentCaster, solid_outlines
from sim.world import load_world

SPEC = load_chair_spec()


@pytest.fixture(scope="module")
def lobby():
    return load_world("stata_lobby")


def inside_points(world, n, rng):
    """n random points in the rooms, none inside a wall or landmark (the
    outlines are boxes of four edges each)."""
    boxes = solid_outlines(world, 0.0)[:, 0].reshape(-1, 4, 2)
    lo, hi = world.bounds()
    out = np.zeros((0, 2))
    while len(out) < n:
        p = rng.uniform(lo, hi, (4 * n, 2))
        free = np.any([points_in_polygon(p, r.polygon) for r in world.regions], axis=0)
        for box in boxes:
            free &= ~points_in_polygon(p, box)
        out = np.concatenate([out, p[free]])
    return out[:n]


def every_beam_against_every_segment(segments, origin, angles, max_range):
    """The caster's definition without its culls: each beam's nearest crossing of any segment."""
    a, e = segments[:, 0], segments[:, 1] - segments[:, 0]
    d = np.stack([np.cos(angles), np.sin(angles)], 1)
    w = a[None] - np.asarray(origin)[None, None]                      # (1, M, 2): a - o
    den = d[:, None, 0] * e[None, :, 1] - d[:, None, 1] * e[None, :, 0]
    with np.errstate(divide="ignore", invalid="ignore"):
        r = (w[..., 0] * e[None, :, 1] - w[..., 1] * e[None, :, 0]) / den       # along the beam
        u = (w[..., 0] * d[:, None, 1] - w[..., 1] * d[:, None, 0]) / den       # along the segment
    r = np.where((r > 0) & (r <= max_range) & (u >= -1e-12) & (u <= 1 + 1e-12), r, np.inf)
    return r.min(axis=1), np.where(np.isfinite(r.min(axis=1)), r.argmin(axis=1), -1)


def test_caster_finds_each_beams_nearest_crossing_of_every_segment(lobby):
    """The C caster's culls (back faces, range, angular spans) lose no hit:
    against the brute-force definition, for the even fan and any angles."""
    lidar = lidars_from_spec(SPEC)[0]
    segments = solid_outlines(lobby, lidar.z)
    caster = SegmentCaster(segments)
    rng = np.random.default_rng(5)
    hits = 0
    for p in inside_points(lobby, 40, rng):
        heading = rng.uniform(-math.pi, math.pi)
        fan, fan_seg = caster.cast(p, heading + lidar.rad0, lidar.step, lidar.n, lidar.max_range, return_index=True)
        ang = heading + lidar.rad0 + lidar.step * np.arange(lidar.n)
        plain, plain_seg = every_beam_against_every_segment(segments, p, ang, lidar.max_range)
        assert np.array_equal(np.isfinite(fan), np.isfinite(plain))
        finite = np.isfinite(fan)
        np.testing.assert_allclose(fan[finite], plain[finite], atol=1e-9)
        assert np.mean(fan_seg == plain_seg) > 0.995    # beams through a corner may name either edge
        sparse = np.sort(rng.uniform(0, 1.9 * math.pi, 50)) + heading
        by_angle = caster.cast_angles(p, sparse, 12.0)
        np.testing.assert_allclose(by_angle, every_beam_against_every_segment(segments, p, sparse, 12.0)[0],
                                   atol=1e-9)
        hits += finite.sum()
    assert hits > 0.9 * 40 * lidar.n                    # indoors nearly every beam meets a wall


def test_sight_lines_are_blocked_exactly_when_they_cross_a_segment(lobby):
    """The binned sight-line test against every segment: random lines, and
    lines that graze what the bins could miss (along the cells' borders,
    axis-aligned, ending on box corners and on edges, from the corners)."""
    segments = solid_outlines(lobby, 1.0)
    caster = SegmentCaster(segments)
    rng = np.random.default_rng(8)
    p, q = inside_points(lobby, 400, rng), inside_points(lobby, 400, rng)
    ends = segments[rng.integers(0, len(segments), 300)]
    on_edges = ends[:, 0] + rng.choice([0.0, 0.5, 1.0, rng.uniform()], (300, 1)) * (ends[:, 1] - ends[:, 0])
    x0, y0 = caster._grid.struct.x0, caster._grid.struct.y0
    border_x = x0 + rng.integers(1, caster._grid.cols - 1, 200).astype(float)
    border_y = y0 + rng.integers(1, caster._grid.rows - 1, 200).astype(float)
    lo, hi = lobby.bounds()
    p = np.concatenate([p, inside_points(lobby, 300, rng), ends[:, 0],
                        np.stack([border_x, rng.uniform(lo[1], hi[1], 200)], 1),
                        np.stack([rng.uniform(lo[0], hi[0], 200), border_y], 1)])
    q = np.concatenate([q, on_edges, ends[:, 1] + rng.normal(0.0, 2.0, (300, 2)),
                        np.stack([border_x, rng.uniform(lo[1], hi[1], 200)], 1),
                        np.stack([rng.uniform(lo[0], hi[0], 200), border_y], 1)])
    a, e = segments[:, 0], segments[:, 1] - segments[:, 0]
    d = q - p
    w = a[None] - p[:, None]
    den = d[:, None, 0] * e[None, :, 1] - d[:, None, 1] * e[None, :, 0]
    with np.errstate(divide="ignore", invalid="ignore"):
        s = (w[..., 0] * e[None, :, 1] - w[..., 1] * e[None, :, 0]) / den
        u = (w[..., 0] * d[:, None, 1] - w[..., 1] * d[:, None, 0]) / den
    plain = ((np.abs(den) > 1e-12) & (s > 0) & (s < 1) & (u >= 0) & (u <= 1)).any(axis=1)
    got = caster.blocked(p, q, margin=0.0)
    assert np.array_equal(got, plain)
    assert 0.2 < got.mean() < 0.99                      # both kinds of sight line were tested
    for part in (slice(0, 700), slice(700, 1300), slice(1300, 1700)):
        assert 0.05 < got[part].mean() < 0.95


def test_one_point_distance_equals_the_array_one_and_keeps_its_slope_bound(lobby):
    grid = build_grid(lobby, clearance=0.5 * lobby.wall_thickness, resolution=0.025)
    rng = np.random.default_rng(2)
    lo, hi = lobby.bounds()
    pts = rng.uniform(lo - 2, hi + 2, (3000, 2))         # some off the grid, which reads 0
    d = grid.distance_at(pts)
    assert np.array_equal(d, [grid.distance_at_xy(x, y) for x, y in pts])
    assert (d == 0).any() and (d > 0.5).any()
    q = pts + rng.normal(0, 0.05, pts.shape)
    assert np.all(np.abs(grid.distance_at(q) - d) <= LIPSCHITZ * np.linalg.norm(q - pts, axis=1) + 1e-9)


class EveryStepFootprint(KinematicChair):
    """The kinematic chair's rule as defined: the footprint's clearance at every step."""

    def allowed(self, pose) -> bool:
        c = self.clearance(pose)
        return c >= self.min_clearance or c >= self.clearance(self.pose) - 1e-6


def test_bounded_collision_checks_give_the_same_drive_as_checking_every_step(lobby):
    """A random wander through the lobby, scraping walls and backing off them:
    identical poses, odometry and collisions, with fewer footprint evaluations.
    (From the lobby's centre: from the world's start, in an office, the
    wander bumps about the office's desk and door.)"""
    start = np.array([*next(r for r in lobby.regions if r.type == "lobby").centroid, 0.0])
    chairs = [cls(lobby, SPEC, start, np.random.default_rng(9)) for cls in (KinematicChair, EveryStepFootprint)]
    evaluations = [0, 0]
    for k, chair in enumerate(chairs):
        def counted(pose, k=k, plain=chair._outline_clearance):
            evaluations[k] += 1
            return plain(pose)
        chair._outline_clearance = counted
    rng = np.random.default_rng(4)
    for _ in range(150):
        stuck = chairs[0].collisions
        v, omega = rng.uniform(0.6, 1.5), rng.uniform(-0.8, 0.8)
        for _ in range(25):
            for chair in chairs:
                chair.step(0.02, v, omega)
            assert np.array_equal(chairs[0].pose, chairs[1].pose)
            if chairs[0].collisions > stuck + 3:
                v, omega = -0.5, rng.choice([-1.0, 1.0])        # back off the wall, turning
    assert np.array_equal(chairs[0].odom, chairs[1].odom)
    assert chairs[0].collisions == chairs[1].collisions > 20
    assert chairs[0].distance > 15.0
    assert evaluations[0] < 0.7 * evaluations[1]


def test_odometry_noise_drawn_ahead_is_two_draws_a_step(lobby):
    """The kinematic chair's odometry against its definition (sim/kinematic.py's
    docstring) with the seeded rng drawing e_s, e_y at every step, over
    700 steps: across two refills of the noise it draws ahead."""
    centre = next(r for r in lobby.regions if r.type == "lobby").centroid
    chair = KinematicChair(lobby, SPEC, (*centre, 0.0), np.random.default_rng(9))
    rng, n = np.random.default_rng(9), chair.noise
    bias = float(rng.normal(0.0, n.yaw_bias_sigma))
    x = y = yaw = 0.0
    for _ in range(700):
        chair.step(0.02, 0.4, 0.5)
        ds, dyaw = chair.v * 0.02, chair.omega * 0.02
        e_s, e_y = rng.standard_normal(2).tolist()
        ds_o, dyaw_o = ds * (1.0 + n.dist_noise * e_s), dyaw * (1.0 + n.turn_noise * e_y) + bias * abs(ds)
        x, y = x + ds_o * math.cos(yaw + 0.5 * dyaw_o), y + ds_o * math.sin(yaw + 0.5 * dyaw_o)
        yaw = wrap_angle(yaw + dyaw_o)
    assert chair.collisions == 0 and chair.distance > 5.0
    assert chair.odom == (x, y, yaw)


def test_noisy_tag_poses_are_their_three_draws():
    """noisy_camera_tag's one draw of 14 normals against the three rng.normal
    draws of its equations (sim/tag_model.py), bit for bit."""
    from sim.cameras import cameras_from_spec
    from sim.tag_model import Sighting, TagModelParams, WorldTag, _small_rotation, noisy_camera_tag
    cam = cameras_from_spec(SPEC)[1]
    tag = WorldTag.facing(3, "office", 0.16, (2.0, 1.0, 1.2), 0.5)
    params = TagModelParams.load()
    rng = np.random.default_rng(8)
    for seed in range(30):
        t, R, corners = rng.normal(0.0, 1.0, 3) + (0, 0, 4.0), _small_rotation(rng.normal(0.0, 1.0, 3)), \
            rng.uniform(0.0, 320.0, (4, 2))
        edge = float(rng.uniform(8.0, 60.0))
        got = noisy_camera_tag(Sighting(tag, cam, edge, 0.9, t, R, corners), params, np.random.default_rng(seed))
        draws = np.random.default_rng(seed)
        lat, dep = params.lateral_gain * t[2] * params.sigma_px / cam.fx, params.depth_gain * t[2] * params.sigma_px / edge
        rot = params.rotation_gain * params.sigma_px / edge
        assert got.t_cam.tobytes() == (t + draws.normal(0.0, 1.0, 3) * np.array([lat, lat, dep])).tobytes()
        assert got.R_cam.tobytes() == (_small_rotation(draws.normal(0.0, rot, 3)) @ R).tobytes()
        assert got.corners.tobytes() == (corners + draws.normal(0.0, params.sigma_px, (4, 2))).tobytes()


def test_tag_sightings_equal_projecting_each_tag_into_each_camera(lobby):
    """The tag model's C loop against its definition, one camera and one
    tag at a time with the cameras' own projection: same (camera, tag)
    pairs in the same order, the same edge lengths, probabilities, corner
    pixels and tag poses in the camera."""
    from sim.cameras import cameras_from_spec
    from sim.scene import tag_quad_centre
    from sim.tag_model import CameraRig, TagArray, TagModelParams, WorldTag, sightings
    cams = cameras_from_spec(SPEC)
    tags = TagArray([WorldTag.facing(t.id, t.type, t.size, tag_quad_centre(t, lobby), t.yaw) for t in lobby.tags()])
    occluder = SegmentCaster(solid_outlines(lobby, float(np.mean([c.mount.t[2] for c in cams]))))
    params = TagModelParams.load()
    rig = CameraRig(cams)
    rng = np.random.default_rng(3)
    seen = 0
    for xy in inside_points(lobby, 150, rng):
        pose = (*xy, rng.uniform(-math.pi, math.pi))
        plain = []
        for cam in cams:
            view = cam.in_world(pose)
            for tag in tags.tags:
                to_cam = view.t - tag.centre
                if np.dot(-tag.R[:, 2], to_cam) < math.cos(math.radians(params.max_view_angle_deg)) * np.linalg.norm(to_cam):
                    continue
                pc = (tag.corners() - view.t) @ view.R
                if np.any(pc[:, 2] <= 0.05):
                    continue
                px = cam.project(pc)
                m = params.margin_px
                if np.any(px < m) or np.any(px > np.array([cam.width, cam.height]) - m):
                    continue
                L = min(np.hypot(*(px[k] - px[(k + 1) % 4])) for k in range(4))
                p = (1 - params.base_miss) / (1 + math.exp(-(L - params.edge50_px) / params.edge_scale_px))
                if p < 1e-3 or L < params.min_edge_px:
                    continue
                c = tag.corners()
                if occluder.blocked(np.tile(view.t[:2], (3, 1)), np.array([c[0, :2], c[1, :2], tag.centre[:2]]),
                                    margin=0.02).any():
                    continue
                plain.append((cam.channel, tag.id, [L, p, *px.ravel(), *view.R.T @ (tag.centre - view.t),
                                                    *(view.R.T @ tag.R).ravel()]))
        fast = [(s.camera.channel, s.tag.id, [s.edge_px, s.p_detect, *s.corners_px.ravel(), *s.t_cam, *s.R_cam.ravel()])
                for s in sightings(tags, rig, pose, occluder, params)]
        assert [f[:2] for f in fast] == [q[:2] for q in plain]
        np.testing.assert_allclose([f[2] for f in fast], [q[2] for q in plain], rtol=1e-9, atol=1e-9)
        seen += len(plain)
    assert seen > 30                                    # the poses did see tags


def test_scalar_rodrigues_equals_scipys_rotation_vector():
    from scipy.spatial.transform import Rotation
    from sim.tag_model import _small_rotation
    rng = np.random.default_rng(6)
    for w in [*rng.normal(0.0, 0.3, (20, 3)), np.zeros(3), np.array([1e-13, 0, 0])]:
        np.testing.assert_allclose(_small_rotation(w), Rotation.from_rotvec(w).as_matrix(), atol=1e-12)


def plain_scan(lidar, caster, pose, rng, noise_m):
    """A scan by its definition: the cast plus float32 noise, clamped, max_range + 1 for no return."""
    origin, heading = lidar.origin(pose)
    r = caster.cast(origin, heading + lidar.rad0, lidar.step, lidar.n, lidar.max_range)
    out = rng.standard_normal(lidar.n, dtype=np.float32)
    out *= noise_m
    out += r
    np.minimum(out, lidar.max_range, out=out)
    np.maximum(out, 0.0, out=out)
    out[r == np.inf] = lidar.max_range + 1.0
    return out


def test_published_scans_are_their_definition_bit_for_bit():
    """Open doorways (misses past 6 m), ranges near zero (1 m noise clamps
    at 0) and near max_range (clamped there), at the chair's and kinematic's
    beam counts; then the bytes against planar_lidar_t.encode."""
    office = load_world("paper_office")
    rng = np.random.default_rng(3)
    misses = zeros = tops = 0
    for lidar in lidars_from_spec(SPEC):
        for step in (lidar.step, math.radians(1.0)):
            short = replace(lidar, step=step, max_range=6.0)
            caster = SegmentCaster(solid_outlines(office, lidar.z))
            for pose in inside_points(office, 8, rng):
                pose = (*pose, rng.uniform(-math.pi, math.pi))
                for noise_m in (0.01, 1.0):
                    seed = int(rng.integers(1 << 30))
                    mine = scan(short, caster, pose, np.random.default_rng(seed), noise_m)
                    plain = plain_scan(short, caster, pose, np.random.default_rng(seed), noise_m)
                    assert mine.dtype == np.float32 and mine.tobytes() == plain.tobytes()
                    misses += int(np.sum(plain == np.float32(7.0)))
                    zeros += int(np.sum(plain == 0.0))
                    tops += int(np.sum(plain == np.float32(6.0)))
                    msg = planar_lidar_t()
                    msg.utime, msg.nranges, msg.ranges = seed, len(plain), plain.tolist()
                    msg.rad0, msg.radstep = float(short.rad0), float(short.step)
                    msg.mount = [short.x, short.y, float(short.yaw)]
                    assert encode_scan(seed, mine, short) == msg.encode()
    assert misses > 0 and zeros > 0 and tops > 0


def test_composition_can_bus_delivers_as_python_cans_virtual_bus():
    """Three ends each, random frames sent from random ends and read at
    random times: every end reads the same frames in the same order from
    both buses (never its own), each a copy the sender's later changes do not reach."""
    rng = np.random.default_rng(11)
    link = []
    ours = [CompositionCanBus(link, "test") for _ in range(3)]
    theirs = [can.Bus(interface="virtual", channel=f"test-speed-{id(link)}") for _ in range(3)]
    got = {id(b): [] for b in ours + theirs}

    def frame(m):
        return (m.arbitration_id, bytes(m.data), m.is_extended_id, m.is_remote_frame, m.dlc)
    try:
        for _ in range(400):
            k = int(rng.integers(3))
            if rng.random() < 0.6:
                data = bytearray(rng.integers(0, 256, int(rng.integers(0, 9))).tolist())
                fid = int(rng.integers(0, 0x800))
                for bus in (ours[k], theirs[k]):
                    sent = can.Message(arbitration_id=fid, data=bytearray(data), is_extended_id=False)
                    bus.send(sent)
                    sent.data[:] = b"\xff" * len(sent.data)
            else:
                for bus in (ours[k], theirs[k]):
                    while (m := bus.recv(timeout=0)) is not None:
                        assert m.is_rx
                        got[id(bus)].append(frame(m))
        for a, b in zip(ours, theirs):
            for bus in (a, b):
                while (m := bus.recv(timeout=0)) is not None:
                    got[id(bus)].append(frame(m))
            assert got[id(a)] == got[id(b)] and len(got[id(a)]) > 100
    finally:
        for bus in ours + theirs:
            bus.shutdown()
    assert link == []


def test_composition_queue_delivers_as_memq():
    """Random subscriptions (names and regexes) made and dropped, messages
    published on channels with and without subscribers, handlers publishing
    and dropping subscriptions in turn, the queue drained at random times:
    every handler gets the same messages in the same order from LocalLCM as
    from memq://."""
    logs = []
    for lc in (lcm.LCM("memq://"), LocalLCM()):
        rng = np.random.default_rng(5)
        got, subs = [], []

        def handler(k, lc=lc, got=got, subs=subs):
            def handle(channel, data):
                got.append((k, channel, data))
                if data[0] % 4 == 0 and len(data) < 3:
                    lc.publish("B", data + b"+")
                if data[0] % 7 == 0 and subs:
                    lc.unsubscribe(subs.pop(data[0] % len(subs)))
            return handle
        for step in range(600):
            op = rng.random()
            if op < 0.1:
                pattern = ["A", "B", "C", "A|B", ".*", "B.*"][int(rng.integers(6))]
                subs.append(lc.subscribe(pattern, handler(step)))
            elif op < 0.15 and subs:
                lc.unsubscribe(subs.pop(int(rng.integers(len(subs)))))
            elif op < 0.8:
                lc.publish("ABCD"[int(rng.integers(4))] + ("X" if rng.random() < 0.2 else ""),
                           bytes([int(rng.integers(256))]))
            else:
                while lc.handle_timeout(0) > 0:
                    pass
        while lc.handle_timeout(0) > 0:
            pass
        logs.append(got)
    assert logs[0] == logs[1] and len(logs[0]) > 300


def test_packed_poses_are_pose_t_encoded():
    rng = np.random.default_rng(2)
    for _ in range(300):
        utime = int(rng.integers(0, 1 << 62))
        x, y, v, omega = rng.normal(0.0, 30.0, 4)
        yaw = float(rng.uniform(-4.0, 4.0))
        args = (utime, x, y, yaw, v, omega) if rng.random() < 0.8 else (utime, float(x), float(y), yaw)
        assert encode_pose(*args) == pose_message(*args).encode()


def test_packed_tag_detections_are_tag_detection_list_t_encoded():
    """Frame sets of 0 to 4 detections, with strings of any length and non-ASCII ones."""
    from chairlcm import tag_detection_list_t, tag_detection_t
    from sim.tag_model import encode_detections
    rng = np.random.default_rng(5)
    words = ["", "office", "kitchen", "CAMERA_LEFT", "küche", "x" * 300]
    for _ in range(200):
        dets = []
        for _ in range(int(rng.integers(0, 5))):
            d = tag_detection_t()
            d.id, d.tag_type, d.camera = int(rng.integers(-1 << 31, 1 << 31)), rng.choice(words), rng.choice(words)
            d.decision_margin = float(rng.normal(0.0, 100.0))
            d.pos_camera, d.pos_world = rng.normal(0.0, 5.0, 3).tolist(), rng.normal(0.0, 5.0, 3).tolist()
            d.orientation_camera, d.orientation_world = rng.normal(0.0, 1.0, 4).tolist(), rng.normal(0.0, 1.0, 4).tolist()
            dets.append(d)
        msg = tag_detection_list_t()
        msg.utime, msg.source = int(rng.integers(0, 1 << 62)), rng.choice(words)
        msg.chair_pose, msg.ndetections, msg.detections = tuple(rng.normal(0.0, 30.0, 3).tolist()), len(dets), dets
        assert encode_detections(msg.utime, msg.source, msg.chair_pose, dets) == msg.encode()
