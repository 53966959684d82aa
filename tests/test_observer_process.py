"""The observer process on rendered frames: composed on memq:// and
standalone over real LCM UDP multicast."""
import subprocess
import time

import lcm
import numpy as np
import pytest

from chairlcm import image_t, process_status_t, region_observation_t, tag_detection_list_t
from procs import channels
from procs.observer.process import Observer
from procs.runtime import Composition
from procs.vocab import TagInfo, TagRegistry

from conftest import PYTHON
from observer_scene import CAMERA_MOUNTS, TagScene, chair_pose, pose_msg

# the chair at (1, 0) in a hallway turned 0.5 rad left; an office tag seen through a door
TAGS = [(20, 2.8, 1.14, -np.pi / 2, 1.2, 0.2),   # hallway, north wall, ahead left
        (21, 5.94, 0.0, np.pi, 1.2, 0.2),         # hallway, end wall ahead
        (40, 3.0, 4.94, -np.pi / 2, 1.2, 0.2)]    # office beyond the north wall's door
WALLS = [((0, -1.2), (6, -1.2)), ((6, -1.2), (6, 1.2)), ((0, -1.2), (0, 1.2)),
         ((0, 1.2), (1.2, 1.2)), ((2.2, 1.2), (6, 1.2)),    # door x 1.2..2.2 into the office
         ((0, 5.0), (6, 5.0))]
BODY = (1.0, 0.0, 0.5)


@pytest.fixture(scope="module")
def rendered():
    scene = TagScene(TAGS, walls=WALLS)
    body = chair_pose(*BODY)
    images = {cam: scene.image_msg(0, body, mount) for cam, mount in CAMERA_MOUNTS.items()}
    lidars = {channels.LIDAR_FRONT: scene.lidar_msg(0, body, mount=(0.55, 0, 0)),
              channels.LIDAR_REAR: scene.lidar_msg(0, body, mount=(-0.45, 0, np.pi))}
    scene.close()
    return images, lidars


def _at(msg, utime):
    out = type(msg).decode(msg.encode())
    out.utime = utime
    return out


class Probe:
    def __init__(self, bus):
        self.got = {channels.TAG_DETECTIONS: [], channels.REGION_OBSERVATION: [], "status": []}
        bus.subscribe(channels.TAG_DETECTIONS, lambda c, m: self.got[c].append(m))
        bus.subscribe(channels.REGION_OBSERVATION, lambda c, m: self.got[c].append(m))
        bus.subscribe(channels.status_channel("observer"), lambda c, m: self.got["status"].append(m))


def _frame_set(comp, bus, rendered, utime, images=None):
    """POSE every 20 ms up to utime, LIDAR and the three images at utime."""
    imgs, lidars = rendered
    comp.run_until(utime)
    for t in range(utime - 100_000, utime + 1, 20_000):
        bus.publish(channels.POSE, pose_msg(t, *BODY))
    for chan, m in lidars.items():
        bus.publish(chan, _at(m, utime))
    for chan, m in (images or imgs).items():
        bus.publish(chan, _at(m, utime))
    comp.drain()


def test_composed_frame_sets_give_world_tags_and_the_region(rendered):
    with Composition(start_us=1_000_000) as comp:
        comp.add(Observer)
        bus = comp.bus("probe")
        probe = Probe(bus)
        for k in range(3):
            _frame_set(comp, bus, rendered, 1_200_000 + k * 100_000)
        dets = probe.got[channels.TAG_DETECTIONS]
        assert len(dets) == 3 and all(d.source == "apriltag" for d in dets)
        last = dets[-1]
        assert last.utime == 1_400_000 and list(last.chair_pose) == pytest.approx(list(BODY))
        by_id = {d.id: d for d in last.detections}
        assert {20, 21, 40} <= set(by_id)
        for tag_id, x, y, _, h, _ in TAGS:
            d = by_id[tag_id]
            assert d.tag_type == {20: "hallway", 21: "hallway", 40: "office"}[tag_id]
            assert np.linalg.norm(np.array(d.pos_world) - [x, y, h]) < 0.15
            assert d.pos_camera[2] > 0 and d.decision_margin > 10
        obs = probe.got[channels.REGION_OBSERVATION][-1]
        assert obs.region_type == "hallway" and not obs.transition
        assert sorted(obs.tag_ids) == [20, 21]
        assert [(s.region_type, s.tag_id) for s in obs.seen] == [("office", 40)]
        assert obs.confidence == pytest.approx(1.0)


def test_bad_frames_are_counted_and_unknown_ids_reported_once(rendered):
    imgs, _ = rendered
    registry = TagRegistry({20: TagInfo(20, "hallway", "region", 0.2),
                            21: TagInfo(21, "hallway", "region", 0.2)}, "test-registry")
    wrong_size, unknown_format, empty = (_at(imgs[channels.CAMERA_CENTER], 0) for _ in range(3))
    wrong_size.data = wrong_size.data[:-10]  # the size field no longer fits width x height
    wrong_size.size = len(wrong_size.data)
    unknown_format.pixelformat = 42
    empty.data, empty.size = b"", 0
    with Composition(start_us=1_000_000) as comp:
        obs = comp.add(Observer, registry=registry)
        bus = comp.bus("probe")
        probe = Probe(bus)
        bad = {channels.CAMERA_LEFT: wrong_size, channels.CAMERA_CENTER: unknown_format,
               channels.CAMERA_RIGHT: empty}
        _frame_set(comp, bus, rendered, 1_200_000, images=bad)
        for k in range(2):
            _frame_set(comp, bus, rendered, 1_300_000 + k * 100_000)
        comp.run_for(1.0)
        assert obs.counts["bad_images"] == 3
        assert obs.counts["unknown_ids"] == 1  # tag 40, seen in two frame sets
        status = probe.got["status"][-1]
        text = "\n".join(status.errors)
        assert "cannot hold" in text and "unknown pixel format 42" in text and "zero bytes" in text
        assert text.count("tag id 40 is not in test-registry") == 1
        assert "bad_images=3" in text
        assert status.handler_errors == 0
        dets = probe.got[channels.TAG_DETECTIONS]
        assert dets and all({d.id for d in m.detections} <= {20, 21} for m in dets)


def test_detections_mode_uses_the_same_region_logic():
    with Composition(start_us=1_000_000) as comp:
        comp.add(Observer, mode="detections")
        bus = comp.bus("probe")
        probe = Probe(bus)
        for k in range(3):
            t = 1_000_000 + k * 100_000
            bus.publish(channels.POSE, pose_msg(t, 1.0 + 0.1 * k, 0.0, 0.0))
            msg = tag_detection_list_t()
            msg.utime, msg.source = t, "sim_geometry"
            msg.chair_pose = [1.0 + 0.1 * k, 0.0, 0.0]
            from chairlcm import tag_detection_t
            d = tag_detection_t()
            d.id, d.tag_type, d.camera, d.decision_margin = 0, "kitchen", channels.CAMERA_CENTER, 50.0
            d.pos_camera, d.orientation_camera = [0.0, 0.0, 3.0], [1.0, 0.0, 0.0, 0.0]
            d.pos_world, d.orientation_world = [4.0, 0.0, 1.2], [1.0, 0.0, 0.0, 0.0]
            msg.detections, msg.ndetections = [d], 1
            bus.publish(channels.TAG_DETECTIONS, msg)
            comp.run_until(t + 50_000)
        got = probe.got[channels.REGION_OBSERVATION]
        assert len(got) == 3 and all(o.region_type == "kitchen" for o in got)
        assert len(probe.got[channels.TAG_DETECTIONS]) == 3  # only the test's own: it publishes none


def test_standalone_over_udp(rendered, lcm_url, spawn):
    imgs, lidars = rendered
    proc = spawn([PYTHON, "-m", "procs.observer", "--lcm-url", lcm_url],
                 stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    lc = lcm.LCM(lcm_url)
    got = []
    lc.subscribe(channels.REGION_OBSERVATION, lambda c, d: got.append(region_observation_t.decode(d)))
    dets = []
    lc.subscribe(channels.TAG_DETECTIONS, lambda c, d: dets.append(tag_detection_list_t.decode(d)))
    deadline = time.monotonic() + 30
    seen = lambda: {d.id for m in dets for d in m.detections}
    # The first observations may be "unknown" (they can go out before the
    # first images are decoded), and under load a frame set can go
    # unprocessed: publish until a region is named and every tag was found.
    while not (got and got[-1].region_type and {20, 21, 40} <= seen()) and time.monotonic() < deadline:
        assert proc.poll() is None, proc.stderr.read().decode()
        now = time.time_ns() // 1000
        for t in (now - 40_000, now - 20_000, now):
            lc.publish(channels.POSE, pose_msg(t, *BODY).encode())
        for chan, m in list(lidars.items()) + list(imgs.items()):
            lc.publish(chan, _at(m, now).encode())
        end = time.monotonic() + 0.2
        while time.monotonic() < end:
            lc.handle_timeout(20)
    assert got, "no REGION_OBSERVATION from the standalone observer"
    assert got[-1].region_type == "hallway"
    assert {20, 21, 40} <= seen()               # each camera's tags, by the real detector
