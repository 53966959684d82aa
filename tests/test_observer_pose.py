"""Tag pose from corners, pose interpolation, and the whole chain on rendered tags."""
import numpy as np
import pytest

from procs.observer.detector import TagDetector, detection_msg
from procs.observer.images import to_gray
from procs.observer.tag_pose import estimate_tag_pose, face_normal_xy, project, tag_corners
from procs.geometry import quat_from_yaw, yaw_of
from procs.observer.transforms import PoseHistory, matrix_to_quat, quat_to_matrix

from observer_scene import CAMERA_MOUNTS, TagScene, chair_pose

K = (440.0, 440.0, 160.0, 120.0)


def _tilted(yaw, pitch):
    cy, sy, cp, sp = np.cos(yaw), np.sin(yaw), np.cos(pitch), np.sin(pitch)
    return np.array([[cy, 0, sy], [0, 1, 0], [-sy, 0, cy]]) @ np.array([[1, 0, 0], [0, cp, -sp], [0, sp, cp]])


def test_pose_from_exact_corners_is_exact():
    R = _tilted(0.5, -0.2)
    t = np.array([0.3, -0.1, 2.5])
    R2, t2, err = estimate_tag_pose(project(tag_corners(0.2), R, t, K), 0.2, K)
    assert np.allclose(t2, t, atol=1e-6)
    assert np.allclose(R2, R, atol=1e-5)
    assert err < 1e-6


def test_pose_with_corner_noise_stays_within_the_position_target():
    rng = np.random.default_rng(3)
    errors = []
    for _ in range(100):
        R = _tilted(rng.uniform(-1.0, 1.0), rng.uniform(-0.1, 0.1))
        t = np.array([rng.uniform(-0.6, 0.6), rng.uniform(-0.2, 0.2), rng.uniform(1.0, 5.0)])
        px = project(tag_corners(0.2), R, t, K) + rng.normal(0.0, 0.3, (4, 2))
        errors.append(np.linalg.norm(estimate_tag_pose(px, 0.2, K)[1] - t))
    assert np.percentile(errors, 95) < 0.15
    assert np.median(errors) < 0.04


def numpy_matrix_to_quat(R):
    """Shepperd's method in numpy, as matrix_to_quat was written before it took Python floats."""
    R = np.asarray(R, float)
    tr = np.trace(R)
    if tr > 0:
        s = 2.0 * np.sqrt(tr + 1.0)
        q = [0.25 * s, (R[2, 1] - R[1, 2]) / s, (R[0, 2] - R[2, 0]) / s, (R[1, 0] - R[0, 1]) / s]
    else:
        i = int(np.argmax(np.diag(R)))
        j, k = (i + 1) % 3, (i + 2) % 3
        s = 2.0 * np.sqrt(1.0 + R[i, i] - R[j, j] - R[k, k])
        q = np.empty(4)
        q[0] = (R[k, j] - R[j, k]) / s
        q[1 + i] = 0.25 * s
        q[1 + j] = (R[j, i] + R[i, j]) / s
        q[1 + k] = (R[k, i] + R[i, k]) / s
    q = np.asarray(q, float)
    return q if q[0] >= 0 else -q


def test_quaternions_of_matrices_are_numpys_bit_for_bit():
    """Random rotations (every branch of Shepperd's method), half turns about
    each axis and diagonals (ties for the largest entry), slightly off
    rotations (the tag model's noisy products), NaN on the diagonal."""
    rng = np.random.default_rng(4)
    qs = rng.normal(size=(3000, 4))
    mats = [quat_to_matrix(q) for q in qs]
    mats += [quat_to_matrix(q) @ (np.eye(3) + rng.normal(0.0, 1e-3, (3, 3))) for q in qs[:500]]
    mats += [np.diag(d) for d in ([1.0, -1.0, -1.0], [-1.0, 1.0, -1.0], [-1.0, -1.0, 1.0], [1.0, 1.0, 1.0],
                                  [-0.0, -0.0, -0.0], [-1.0, -1.0, -1.0])]
    mats += [quat_to_matrix([0.0, *axis]) for axis in np.eye(3)] + [np.arange(9.0).reshape(3, 3).T * -1.0]
    mats += [np.diag([1.0, np.nan, -1.0]), np.full((3, 3), np.nan)]
    branches = set()
    with np.errstate(invalid="ignore"):
        for R in mats:
            want = numpy_matrix_to_quat(R)
            got = matrix_to_quat(R)
            assert got.dtype == want.dtype and got.tobytes() == want.tobytes(), R
            branches.add(-1 if np.trace(R) > 0 else int(np.argmax(np.diag(R))))
    assert branches == {-1, 0, 1, 2}


def test_quaternion_round_trip_and_yaw():
    rng = np.random.default_rng(0)
    for _ in range(20):
        q = rng.normal(size=4)
        q /= np.linalg.norm(q)
        q = q if q[0] >= 0 else -q
        assert np.allclose(matrix_to_quat(quat_to_matrix(q)), q, atol=1e-9)
    assert yaw_of(quat_from_yaw(2.5)) == pytest.approx(2.5)


def test_pose_history_interpolates_at_the_image_time_not_the_latest():
    h = PoseHistory()
    h.add(1_000_000, [0, 0, 0], quat_from_yaw(0.0), [1, 0, 0])
    h.add(1_100_000, [0.1, 0, 0], quat_from_yaw(0.2), [1, 0, 0])
    h.add(1_200_000, [0.2, 0, 0], quat_from_yaw(0.4), [1, 0, 0])
    mid = h.at(1_050_000)
    assert mid.t[0] == pytest.approx(0.05)
    assert np.arctan2(mid.R[1, 0], mid.R[0, 0]) == pytest.approx(0.1)
    ahead = h.at(1_250_000)  # the frame came before its pose: extrapolate a little
    assert ahead.t[0] == pytest.approx(0.25)
    assert h.at(1_500_000) is None  # too far ahead
    assert h.at(900_000) is None    # older than the history


@pytest.mark.parametrize("distance", [1.0, 2.5, 4.0, 5.0])
def test_rendered_tag_world_position(distance):
    yaw = 0.3
    body = chair_pose(1.0, -0.5, yaw)
    mount = CAMERA_MOUNTS["CAMERA_CENTER"]
    cam_world = body.compose(mount)
    # the tag faces the camera, a little turned, 1.2 m up, `distance` ahead of the camera
    at = cam_world.t[:2] + distance * np.array([np.cos(yaw + 0.05), np.sin(yaw + 0.05)])
    facing = yaw + np.pi - 0.4
    s = TagScene([(44, at[0], at[1], facing, 1.2, 0.2)])
    try:
        img = s.image_msg(123, body, mount)
    finally:
        s.close()
    up = (body.R @ mount.R).T @ [0, 0, 1.0]
    tags, unknown = TagDetector().detect(to_gray(img), (img.fx, img.fy, img.cx, img.cy), lambda i: 0.2, up)
    assert unknown == [] and [t.id for t in tags] == [44]
    det = detection_msg(tags[0], "office", "CAMERA_CENTER", mount, body)
    assert np.linalg.norm(np.array(det.pos_world) - [at[0], at[1], 1.2]) < 0.03 * distance
    # the tag's outward normal is -z of the tag frame (tag_pose's convention)
    normal = quat_to_matrix(det.orientation_world)[:, 2] * -1
    assert np.degrees(np.arccos(np.clip(normal[:2] @ [np.cos(facing), np.sin(facing)], -1, 1))) < 10
    assert abs(normal[2]) < 0.1
    assert face_normal_xy(det.orientation_world) == pytest.approx(normal[:2] / np.hypot(*normal[:2]))


def test_face_normal_of_wall_tags_and_of_a_flat_one():
    for facing in (0.0, 1.2, np.pi, -2.5):
        f = np.array([np.cos(facing), np.sin(facing), 0.0])
        right = np.array([-np.sin(facing), np.cos(facing), 0.0])
        R = np.column_stack([right, [0.0, 0.0, -1.0], -f])      # x right, y down, z into the wall
        assert face_normal_xy(matrix_to_quat(R)) == pytest.approx(f[:2])
    assert face_normal_xy(matrix_to_quat(np.diag([1.0, -1.0, -1.0]))) is None   # face up
