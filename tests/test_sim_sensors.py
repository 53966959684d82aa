"""Simulated sensors against the floor plan: LIDAR ranges, the rendered
tag36h11 quads that Debian's AprilTag detector reads, camera messages, and
geometric tag detections in the local frame."""
import math

import apriltag
import numpy as np
import pytest

from procs import channels
from procs.chairspec import load_chair_spec
from procs.observer.images import to_gray
from procs.runtime import Composition
from sim.lidar import lidars_from_spec, scan
from sim.physics import PhysicsChair
from sim.raycast2d import SegmentCaster, solid_outlines
from sim.compose import add_simulated_chair
from sim.world import load_world

SPEC = load_chair_spec()


@pytest.fixture(scope="module")
def office():
    return load_world("paper_office")


@pytest.fixture(scope="module")
def physics(office):
    pc = PhysicsChair(office, SPEC, (12.0, 1.2, 0.0))
    yield pc
    pc.close()


def beam(lidar, ranges, angle_deg):
    return ranges[int(round((math.radians(angle_deg) - lidar.rad0) / lidar.step))]


def test_lidar_ranges_match_the_floor_plan(office):
    front = next(l for l in lidars_from_spec(SPEC) if l.channel == channels.LIDAR_FRONT)
    assert front.n == 1081
    caster = SegmentCaster(solid_outlines(office, front.z))
    r = scan(front, caster, (12.0, 1.2, 0.0), np.random.default_rng(0))
    sx = 12.0 + front.x                        # the scanner, 0.55 m ahead of the axle
    assert beam(front, r, 0) == pytest.approx(23.95 - sx, abs=0.04)        # far end wall's face
    assert beam(front, r, 90) == pytest.approx(2.35 - 1.2, abs=0.04)       # north wall's face
    assert beam(front, r, -90) == pytest.approx(1.2 - 0.5, abs=0.04)       # the water fountain's face
    # noise is centimetre-sized and seeded
    r2 = scan(front, caster, (12.0, 1.2, 0.0), np.random.default_rng(1))
    d = (r - r2)[r < front.max_range]
    assert 0.005 < np.std(d) / np.sqrt(2) < 0.02
    rear = next(l for l in lidars_from_spec(SPEC) if l.channel == channels.LIDAR_REAR)
    rr = scan(rear, caster, (12.0, 1.2, 0.0), np.random.default_rng(0))
    assert beam(rear, rr, 0) == pytest.approx(12.0 + rear.x - 0.05, abs=0.04)   # west end wall, behind


def test_planar_cast_agrees_with_pybullet_ray_tests(office, physics):
    """The 2D caster against pybullet's own rayTestBatch on the built scene."""
    front = lidars_from_spec(SPEC)[0]
    caster = SegmentCaster(solid_outlines(office, front.z))
    for pose in [(12.0, 1.2, 0.0), (2.0, 5.0, -1.3), (22.0, 4.0, 2.5), (6.0, -2.0, 0.7)]:
        origin, heading = front.origin(pose)
        mine = caster.cast(origin, heading + front.rad0, front.step, front.n, front.max_range)
        ang = heading + front.rad0 + front.step * np.arange(front.n)
        fr = np.tile([origin[0], origin[1], front.z], (front.n, 1))
        to = fr + front.max_range * np.stack([np.cos(ang), np.sin(ang), np.zeros_like(ang)], 1)
        hits = physics.pb.rayTestBatch(fr.tolist(), to.tolist(), collisionFilterMask=1)
        theirs = np.array([h[2] * front.max_range if h[0] >= 0 else np.inf for h in hits])
        both = np.isfinite(mine) & np.isfinite(theirs)
        assert np.mean(np.isfinite(mine) == np.isfinite(theirs)) > 0.995
        # beams that graze a corner may differ; all others within Bullet's collision margin
        assert np.mean(np.abs(mine[both] - theirs[both]) < 0.01) > 0.995


@pytest.mark.parametrize("renderer", ["raycast", "pybullet"])
def test_full_fidelity_publishes_camera_images(renderer):
    with Composition() as comp:
        add_simulated_chair(comp, "paper_office", fidelity="full", start_pose=[20.0, 1.2, 0.0],
                            camera_size=(640, 480), renderer=renderer)
        probe = comp.bus("probe")
        got = {c: [] for c in channels.CAMERAS}
        for c in channels.CAMERAS:
            probe.subscribe(c, lambda ch, m: got[ch].append(m))
        comp.run_for(0.25)
    for c in channels.CAMERAS:
        assert len(got[c]) == 3                 # 10 Hz: t = 0, 0.1, 0.2
        img = got[c][-1]
        gray = to_gray(img)                     # the observer's own decoding
        assert gray.shape == (480, 640)
        assert img.fx == pytest.approx(320 / math.tan(math.radians(20)))
        assert (img.cx, img.cy) == (320, 240)
        assert img.cam_pos[2] == pytest.approx(1.2)
    # all three at the same instant, so the observer groups them as one set
    assert len({got[c][-1].utime for c in channels.CAMERAS}) == 1
    # the centre camera looks down the hallway at tag 21 (3.4 m off)
    ids = [d["id"] for d in apriltag.apriltag("tag36h11").detect(to_gray(got[channels.CAMERA_CENTER][-1]))]
    assert 21 in ids


def test_fast_tag_detections_are_in_the_local_frame(office):
    start = np.array([2.0, 5.0, -math.pi / 2])        # in office_1, facing its door
    with Composition() as comp:
        add_simulated_chair(comp, office, fidelity="kinematic", start_pose=start, seed=3)
        probe = comp.bus("probe")
        sets = []
        probe.subscribe(channels.TAG_DETECTIONS, lambda ch, m: sets.append(m))
        comp.run_for(3.0)
    dets = [d for m in sets for d in m.detections]
    assert sets and all(m.source == "sim_geometry" for m in sets)
    assert dets, "nothing seen through the office door"
    by_id = {t.id: t for t in office.tags()}
    c, s = math.cos(-start[2]), math.sin(-start[2])
    for d in dets:
        tag = by_id[d.id]
        assert d.tag_type == tag.type
        # the world position expressed in local (origin and heading of the start pose)
        rel = tag.at - start[:2]
        local = np.array([c * rel[0] - s * rel[1], s * rel[0] + c * rel[1]])
        rng = np.linalg.norm(d.pos_camera)
        assert np.linalg.norm(np.array(d.pos_world[:2]) - local) < 0.1 + 0.05 * rng ** 1.5
        assert abs(d.pos_world[2] - tag.height) < 0.1
    # the chair stood still: chair_pose is the odometry pose, the local origin
    assert np.allclose(sets[-1].chair_pose, 0.0, atol=1e-9)
