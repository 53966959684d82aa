"""A tag's pose in the camera frame from its four image corners.

Tag frame: origin at the centre of the black square, x to the right and y
down as the tag's bitmap is printed, z into the wall (so a tag seen head-on
has the identity rotation; its outward normal is -z). Corners are in the
detector's order lb, rb, rt, lt (left-bottom, right-bottom, right-top,
left-top of the bitmap), which in the tag frame are

    lb (-s/2, +s/2), rb (+s/2, +s/2), rt (+s/2, -s/2), lt (-s/2, -s/2).

The pose is the planar homography's decomposition (Zhang's method: with
normalised image points, H ~ [r1 r2 t]) refined by Gauss-Newton on the
pixel reprojection error of the four corners, as AprilTag's own pose
estimator does. Pure numpy, no OpenCV.
"""
import numpy as np

CORNER_SIGNS = np.array([[-1.0, 1.0], [1.0, 1.0], [1.0, -1.0], [-1.0, -1.0]])


def face_normal_xy(orientation) -> np.ndarray | None:
    """The horizontal direction a tag's face looks (its outward normal -z)
    given its orientation quaternion (w, x, y, z, tag to world), as a unit xy
    vector; None for a tag seen lying nearly flat."""
    w, x, y, z = np.asarray(orientation, float) / np.linalg.norm(orientation)
    n = -np.array([2 * (x * z + w * y), 2 * (y * z - w * x)])   # -(third column), x and y rows
    length = float(np.hypot(*n))
    return n / length if length > 0.5 else None


def tag_corners(size: float) -> np.ndarray:
    """(4, 3) corner positions in the tag frame, detector order."""
    return np.hstack([CORNER_SIGNS * (size / 2), np.zeros((4, 1))])


def homography_dlt(src: np.ndarray, dst: np.ndarray) -> np.ndarray:
    """3x3 H with dst ~ H @ [src, 1], from four or more point pairs."""
    rows = []
    for (x, y), (u, v) in zip(src, dst):
        rows.append([x, y, 1, 0, 0, 0, -u * x, -u * y, -u])
        rows.append([0, 0, 0, x, y, 1, -v * x, -v * y, -v])
    _, _, vt = np.linalg.svd(np.asarray(rows, float))
    return vt[-1].reshape(3, 3)


def _nearest_rotation(M: np.ndarray) -> np.ndarray:
    u, _, vt = np.linalg.svd(M)
    R = u @ vt
    if np.linalg.det(R) < 0:
        R = u @ np.diag([1, 1, -1]) @ vt
    return R


def pose_from_homography(H: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """R, t from a homography in normalised coordinates (tag plane z = 0)."""
    h1, h2, h3 = H[:, 0], H[:, 1], H[:, 2]
    lam = 2.0 / (np.linalg.norm(h1) + np.linalg.norm(h2))
    if h3[2] * lam < 0:  # the tag is in front of the camera
        lam = -lam
    r1, r2 = lam * h1, lam * h2
    R = _nearest_rotation(np.column_stack([r1, r2, np.cross(r1, r2)]))
    return R, lam * h3


def _rodrigues(w: np.ndarray) -> np.ndarray:
    th = np.linalg.norm(w)
    K = np.array([[0, -w[2], w[1]], [w[2], 0, -w[0]], [-w[1], w[0], 0]])
    if th < 1e-12:
        return np.eye(3) + K
    return np.eye(3) + np.sin(th) / th * K + (1 - np.cos(th)) / th ** 2 * K @ K


def project(points: np.ndarray, R: np.ndarray, t: np.ndarray, K: tuple) -> np.ndarray:
    """Pixel coordinates (N, 2) of tag-frame points under pose R, t."""
    fx, fy, cx, cy = K
    pc = points @ R.T + t
    return np.column_stack([fx * pc[:, 0] / pc[:, 2] + cx, fy * pc[:, 1] / pc[:, 2] + cy])


def _residual_and_jacobian(R, t, obj, px, K):
    """Reprojection residuals (2N,) and their Jacobian (2N, 6) with respect to
    a left rotation increment w (R <- exp(w) R) and a translation increment."""
    fx, fy, cx, cy = K
    q = obj @ R.T                       # rotated points
    pc = q + t
    x, y, z = pc[:, 0], pc[:, 1], pc[:, 2]
    r = np.column_stack([fx * x / z + cx - px[:, 0], fy * y / z + cy - px[:, 1]]).ravel()
    dproj = np.zeros((len(obj), 2, 3))  # d(u, v) / d(pc)
    dproj[:, 0, 0], dproj[:, 0, 2] = fx / z, -fx * x / z ** 2
    dproj[:, 1, 1], dproj[:, 1, 2] = fy / z, -fy * y / z ** 2
    skew = np.zeros((len(obj), 3, 3))   # d(pc) / dw = -[q]x
    skew[:, 0, 1], skew[:, 0, 2], skew[:, 1, 2] = q[:, 2], -q[:, 1], q[:, 0]
    skew[:, 1, 0], skew[:, 2, 0], skew[:, 2, 1] = -q[:, 2], q[:, 1], -q[:, 0]
    J = np.concatenate([dproj @ skew, dproj], axis=2).reshape(-1, 6)
    return r, J


def refine_pose(R: np.ndarray, t: np.ndarray, obj: np.ndarray, px: np.ndarray, K: tuple,
                iterations: int = 15, rel_tol: float = 1e-8) -> tuple[np.ndarray, np.ndarray, float]:
    """Levenberg-Marquardt (damped Gauss-Newton) on the pixel reprojection
    error, analytic Jacobian; the rotation is updated as R <- exp(w) R.
    Returns R, t and the RMS reprojection error of the corners in pixels."""
    r, J = _residual_and_jacobian(R, t, obj, px, K)
    cost, mu = r @ r, 1e-3
    for _ in range(iterations):
        A, g = J.T @ J, J.T @ r
        improved = False
        while mu < 1e6:
            step = np.linalg.solve(A + mu * np.diag(np.diag(A) + 1e-12), -g)
            R_new, t_new = _rodrigues(step[:3]) @ R, t + step[3:]
            r_new, J_new = _residual_and_jacobian(R_new, t_new, obj, px, K)
            cost_new = r_new @ r_new
            if cost_new < cost:
                improved = cost - cost_new > rel_tol * cost
                R, t, r, J, cost = R_new, t_new, r_new, J_new, cost_new
                mu = max(mu / 10, 1e-9)
                break
            mu *= 10
        if not improved:
            break
    return R, t, float(np.sqrt(cost / len(px)))


def estimate_tag_pose(corners_px: np.ndarray, size: float, K: tuple, up=None,
                      ambiguity_px: float = 0.3) -> tuple[np.ndarray, np.ndarray, float]:
    """Tag-to-camera rotation R, translation t (m, tag centre in the optical
    frame) and RMS reprojection error (px), from detector-ordered corners.

    A small or distant tag has two poses that fit its corners almost equally
    (the normal mirrored about the line of sight). Both are refined; the
    better fit wins unless the two fit within ambiguity_px of each other and
    `up` (the world's up direction in the camera frame) is given: tags hang
    on vertical walls, so then the pose whose tag y axis is closer to down wins.
    """
    fx, fy, cx, cy = K
    corners_px = np.asarray(corners_px, float)
    norm = np.column_stack([(corners_px[:, 0] - cx) / fx, (corners_px[:, 1] - cy) / fy])
    obj = tag_corners(size)
    R, t = pose_from_homography(homography_dlt(obj[:, :2], norm))
    first = refine_pose(R, t, obj, corners_px, K)
    other = refine_pose(_mirror_normal(first[0], first[1]), first[1], obj, corners_px, K)
    if up is not None and abs(first[2] - other[2]) < ambiguity_px:
        up = np.asarray(up, float)
        return max((first, other), key=lambda c: -float(c[0][:, 1] @ up))
    return other if other[2] < first[2] else first


def _mirror_normal(R: np.ndarray, t: np.ndarray) -> np.ndarray:
    """R turned by the smallest rotation that mirrors the tag normal about the line of sight."""
    n, v = R[:, 2], t / np.linalg.norm(t)
    m = 2 * np.dot(n, v) * v - n
    axis = np.cross(n, m)
    s = np.linalg.norm(axis)
    if s < 1e-9:
        return R
    angle = np.arctan2(s, np.dot(n, m))
    return _rodrigues(axis / s * angle) @ R
