"""The mapper process: composed on memq:// under a simulated clock with the
messages the LIDARs, the observer and the language process would send along
the paper_office drive; standalone over real UDP multicast; and `chair map
plot` on an LCM log of its output."""
import subprocess
import sys
import time

import lcm
import numpy as np
import pytest

from chairlcm import (annotation_set_t, annotation_t, planar_lidar_t, region_observation_t,
                      region_sighting_t, semantic_map_t, tag_detection_list_t, tag_detection_t)
from drivers.can_motor.driver import pose_message
from mapper_drive import PAPER_OFFICE_ROUTE, observe_drive, paper_office, rooms_met, sub_multiset
from procs import channels
from procs.mapper.process import Mapper
from procs.mapper.symbols import hypothesis_id
from procs.observer.tag_pose import face_normal_xy
from procs.observer.transforms import matrix_to_quat
from procs.runtime import Composition
from sim.raycast2d import SegmentCaster, solid_outlines
from test_mapper_occupancy import scans_at

COMMAND = "po-01"


def lidar_msgs(utime, caster, pose):
    out = []
    for chan, (ranges, rad0, step, mount) in zip(channels.LIDARS, scans_at(caster, pose)):
        m = planar_lidar_t()
        m.utime = utime
        m.ranges = ranges.astype(float).tolist()
        m.nranges = len(m.ranges)
        m.rad0, m.radstep = rad0, step
        m.mount = list(mount)
        out.append((chan, m))
    return out


def tags_msg(utime, step):
    """What the observer detects at the step: the tags supporting the chair's
    region and those it sees of others, each facing the way its face looks."""
    m = tag_detection_list_t()
    m.utime, m.source, m.chair_pose = utime, "sim_geometry", list(step.pose)
    seen = {tid: (rtype, (x, y)) for tid, rtype, x, y in step.seen}
    for tid, (rtype, (x, y)) in {**{t: (step.region_type, xy) for t, xy in step.support.items()}, **seen}.items():
        d = tag_detection_t()
        d.id, d.tag_type, d.camera = tid, rtype, channels.CAMERA_CENTER
        d.pos_world = [x, y, 1.2]
        d.orientation_world = d.orientation_camera = [float(q) for q in facing_quat(step.facing[tid])]
        m.detections.append(d)
    m.ndetections = len(m.detections)
    return m


def facing_quat(facing) -> np.ndarray:
    """A wall tag's orientation (tag to world) whose face looks along facing
    (xy): its z axis into the wall, its y axis down, as the observer gives it."""
    fx, fy = facing
    R = np.array([[-fy, 0.0, -fx], [fx, 0.0, -fy], [0.0, -1.0, 0.0]])
    return matrix_to_quat(R)


def test_a_drive_tag_s_orientation_faces_the_way_its_tag_looks():
    for yaw in np.radians([0.0, 90.0, 180.0, -90.0, 30.0]):
        facing = (np.cos(yaw), np.sin(yaw))
        assert face_normal_xy(facing_quat(facing)) == pytest.approx(facing, abs=1e-9)


def region_msg(utime, step):
    m = region_observation_t()
    m.utime, m.region_type, m.transition, m.confidence = utime, step.region_type, step.transition, 0.9
    m.tag_ids = sorted(step.support)
    m.ntags = len(m.tag_ids)
    for tid, rtype, x, y in step.seen:
        s = region_sighting_t()
        s.region_type, s.tag_id, s.pos = rtype, tid, [x, y, 1.2]
        m.seen.append(s)
    m.nseen = len(m.seen)
    return m


def annotations_msg(utime, sets, command_id=COMMAND):
    m = annotation_set_t()
    m.utime, m.command_id = utime, command_id
    for p, syms in sets:
        a = annotation_t()
        a.p, a.symbols, a.nsymbols = p, list(syms), len(syms)
        m.sets.append(a)
    m.n = len(m.sets)
    return m


@pytest.fixture(scope="module")
def composed_run(tmp_path_factory):
    """Drive the whole route at 1 m/s composed; record every message in an LCM log."""
    world = paper_office()
    caster = SegmentCaster(solid_outlines(world, 0.3))
    drive = observe_drive(world, PAPER_OFFICE_ROUTE)
    log_path = tmp_path_factory.mktemp("mapper") / "run.lcmlog"
    log = lcm.EventLog(str(log_path), "w", overwrite=True)
    got = {channels.SEMANTIC_MAP: [], channels.OCCUPANCY_GRID: [], channels.status_channel("mapper"): []}
    t0 = 1_000_000
    with Composition(start_us=t0) as comp:
        mapper = comp.add(Mapper, n_particles=100, seed=0)
        probe = comp.bus("probe")
        for chan in got:
            probe.subscribe(chan, lambda ch, m: got[ch].append(m))
        for chan in (channels.SEMANTIC_MAP, channels.OCCUPANCY_GRID, channels.POSE):
            comp.lc.subscribe(chan, lambda ch, data: log.write_event(comp.clock.now_us(), ch, data))
        for i, step in enumerate(drive):
            utime = t0 + int(step.t * 1e6)
            comp.run_until(utime)
            probe.publish(channels.POSE, pose_message(utime, *step.pose))
            for chan, m in lidar_msgs(utime, caster, step.pose):
                probe.publish(chan, m)
            probe.publish(channels.TAG_DETECTIONS, tags_msg(utime, step))
            probe.publish(channels.REGION_OBSERVATION, region_msg(utime, step))
            if i == 1:
                probe.publish(channels.LANGUAGE_ANNOTATIONS, annotations_msg(
                    utime, [(0.8, ["kitchen", "kitchen(down(hallway))"]), (0.2, ["kitchen"])]))
            if i == 3:   # bad input: garbage bytes, and a symbol outside the vocabulary
                comp.lc.publish(channels.REGION_OBSERVATION, b"\x00garbage")
                probe.publish(channels.LANGUAGE_ANNOTATIONS, annotations_msg(utime, [(1.0, ["kitchn"])], "bad"))
            comp.drain()
        end = t0 + int(drive[-1].t * 1e6) + 1_000_000
        comp.run_until(end)
        status = mapper.status()
    log.close()
    return dict(drive=drive, got=got, log=log_path, t0=t0, end=end, status=status)


def test_publishes_the_map_at_2_hz_and_the_grid_at_1_hz(composed_run):
    got, span = composed_run["got"], (composed_run["end"] - composed_run["t0"]) * 1e-6
    maps = [m.utime for m in got[channels.SEMANTIC_MAP]]
    grids = [m.utime for m in got[channels.OCCUPANCY_GRID]]
    assert len(maps) >= 2 * span - 1 and len(grids) >= span - 1
    assert max(np.diff(maps)) <= 500_000 and max(np.diff(grids)) <= 1_000_000
    assert got[channels.OCCUPANCY_GRID][-1].nfrontiers >= 1


def test_the_map_grounds_the_kitchen_and_keeps_ids_across_particles(composed_run):
    maps = composed_run["got"][channels.SEMANTIC_MAP]
    early = next(m for m in maps if any(not r.observed for p in m.particles for r in p.regions))
    kit = hypothesis_id(COMMAND, "kitchen(down(hallway))", "figure")
    hall = hypothesis_id(COMMAND, "kitchen(down(hallway))", "landmark")
    ids = {r.id for p in early.particles for r in p.regions if not r.observed}
    assert {kit, hall} <= ids
    last = maps[-1]
    # rooms seen through their doors from the hallway are in the map too (the
    # observer may miss some of what the scripted drive's cameras would see)
    observed = sorted(r.region_type for r in last.particles[0].regions if r.observed)
    assert sub_multiset(["bathroom", "hallway", "kitchen", "office"], observed)
    assert sub_multiset(observed, rooms_met(paper_office(), observe_drive(paper_office(), PAPER_OFFICE_ROUTE)))
    real_kitchen = next(r.id for r in last.particles[0].regions if r.region_type == "kitchen" and r.observed)
    for p in last.particles:    # observed regions are identical in every particle
        assert [(r.id, r.region_type) for r in p.regions if r.observed] == \
            [(r.id, r.region_type) for r in last.particles[0].regions if r.observed]
    grounded = sum(p.weight for p in last.particles if real_kitchen in p.grounded_to)
    assert grounded >= 0.9
    assert sum(p.weight for p in last.particles) == pytest.approx(1.0)


def test_bad_input_is_counted_and_reported_not_fatal(composed_run):
    st = composed_run["status"]
    assert st.decode_errors >= 1 and st.handler_errors >= 1
    assert any("kitchn" in e for e in st.errors)
    assert any(e.startswith("nodes=") for e in st.errors)
    # it went on mapping after the bad input
    assert composed_run["got"][channels.SEMANTIC_MAP][-1].nnodes > 30


def test_chair_map_plot_draws_a_log(composed_run, tmp_path):
    out = tmp_path / "map.png"
    r = subprocess.run([sys.executable, "-m", "procs.cli", "map", "plot", str(composed_run["log"]),
                        "--at", "12", "--out", str(out)], capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, r.stderr
    assert "map at 1" in r.stdout
    import matplotlib.image as mpimg
    img = mpimg.imread(out)
    assert img.shape[0] > 300 and img[..., :3].std() > 0.05   # a drawing, not a blank page
    bad = subprocess.run([sys.executable, "-m", "procs.cli", "map", "plot", str(tmp_path / "none.lcmlog"),
                          "--out", str(out)], capture_output=True, text=True, timeout=60)
    assert bad.returncode == 1 and "none.lcmlog" in bad.stderr


def test_standalone_over_udp(lcm_url, spawn):
    spawn([sys.executable, "-m", "procs.mapper", "--lcm-url", lcm_url, "--particles", "20"])
    lc = lcm.LCM(lcm_url)
    maps, statuses = [], []
    lc.subscribe(channels.SEMANTIC_MAP, lambda ch, d: maps.append(semantic_map_t.decode(d)))
    lc.subscribe(channels.status_channel("mapper"), lambda ch, d: statuses.append(d))
    step = observe_drive(paper_office(), PAPER_OFFICE_ROUTE)[0]
    deadline = time.monotonic() + 30
    while time.monotonic() < deadline:
        utime = int(time.time() * 1e6)
        lc.publish(channels.POSE, pose_message(utime, *step.pose).encode())
        lc.publish(channels.REGION_OBSERVATION, region_msg(utime, step).encode())
        lc.handle_timeout(100)
        if statuses and any(p.nregions for m in maps for p in m.particles):
            break
    assert statuses, "no STATUS_MAPPER"
    office = [r for m in maps for p in m.particles for r in p.regions]
    assert office and office[-1].region_type == "office" and office[-1].observed
    # before any command the 20 particles are identical: sent once, with all the weight
    assert maps[-1].nparticles == 1 and maps[-1].particles[0].weight == pytest.approx(1.0)


def test_relations_are_taken_from_where_the_command_was_spoken():
    with Composition(start_us=0) as comp:
        mapper = comp.add(Mapper, n_particles=10, seed=0)
        probe = comp.bus("probe")
        for t, x in [(1.0, 0.0), (2.0, 5.0), (3.0, 9.0)]:
            comp.run_until(int(t * 1e6))
            probe.publish(channels.POSE, pose_message(int(t * 1e6), x, 0.0, 0.0))
            comp.drain()
        probe.publish(channels.LANGUAGE_ANNOTATIONS,
                      annotations_msg(int(2.3e6), [(1.0, ["kitchen(down(hallway))"])]))
        comp.drain()
        assert mapper.filter.edges[0].robot[0] == pytest.approx(5.0)


def test_without_region_observations_motion_still_makes_nodes():
    got = []
    with Composition(start_us=0) as comp:
        comp.add(Mapper, n_particles=10, seed=0)
        probe = comp.bus("probe")
        probe.subscribe(channels.SEMANTIC_MAP, lambda ch, m: got.append(m))
        for i in range(40):                       # 4 m at 1 m/s, no observer
            comp.run_until(int(i * 0.1e6))
            probe.publish(channels.POSE, pose_message(int(i * 0.1e6), 0.1 * i, 0.0, 0.0))
            comp.drain()
        comp.run_for(0.5)
        assert got[-1].nnodes >= 5 and all(p.nregions == 0 for p in got[-1].particles)
        step = observe_drive(paper_office(), PAPER_OFFICE_ROUTE)[0]
        probe.publish(channels.REGION_OBSERVATION, region_msg(comp.clock.now_us(), step))
        comp.run_for(0.6)
        regions = got[-1].particles[0].regions
        assert [r.region_type for r in regions] == ["office"] and regions[0].nnodes == 1


def test_no_grid_is_published_before_a_scan_lands():
    """A pose alone makes the grid but observes nothing: the first
    OCCUPANCY_GRID waits for a scan, and holds cells."""
    world = paper_office()
    caster = SegmentCaster(solid_outlines(world, 0.3))
    pose = observe_drive(world, PAPER_OFFICE_ROUTE)[0].pose
    grids = []
    t0 = 1_000_000
    with Composition(start_us=t0) as comp:
        comp.add(Mapper, n_particles=10, seed=0)
        probe = comp.bus("probe")
        probe.subscribe(channels.OCCUPANCY_GRID, lambda ch, m: grids.append(m))
        for k in range(30):                                  # 3 s of poses
            probe.publish(channels.POSE, pose_message(t0 + k * 100_000, *pose))
            comp.run_until(t0 + (k + 1) * 100_000)
        assert grids == []
        utime = t0 + 3_000_000
        for chan, m in lidar_msgs(utime, caster, pose):
            probe.publish(chan, m)
        comp.run_until(utime + 1_500_000)
    assert grids and all(g.width > 0 and g.height > 0 and len(g.cells) == g.size for g in grids)
