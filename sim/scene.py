"""Build a world file's floor in a pybullet client: floor, walls (every wall
segment of World.wall_segments as a box), landmarks as boxes, and every tag
as a textured quad carrying its real tag36h11 bitmap.

Walls and landmarks are in collision group WORLD_GROUP, the floor in
FLOOR_GROUP; the chair's body is in CHAIR_GROUP and meets both, its wheels
and casters meet the floor only (sim/physics.py).
"""
from __future__ import annotations

import os
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from .tag_bitmaps import quad_edge, texture_file

WORLD_GROUP = 1
CHAIR_GROUP = 2
FLOOR_GROUP = 4
#: tags stand this far (m) proud of their wall's surface, so the wall never covers them
TAG_STANDOFF = 0.004

WALL_RGBA = (0.62, 0.62, 0.60, 1.0)
FLOOR_RGBA = (0.35, 0.33, 0.30, 1.0)
LANDMARK_RGBA = (0.55, 0.40, 0.25, 1.0)


def cache_dir() -> Path:
    base = os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache")
    return Path(base) / "chair" / "sim"


@dataclass
class Scene:
    floor: int
    walls: list[int] = field(default_factory=list)
    landmarks: dict[str, int] = field(default_factory=dict)
    tags: dict[int, int] = field(default_factory=dict)  # tag id -> body id
    tag_centres: dict[int, np.ndarray] = field(default_factory=dict)  # where the quad was placed


def _world_body(pb, col, vis, pos, yaw=0.0, group=WORLD_GROUP) -> int:
    body = pb.createMultiBody(baseMass=0, baseCollisionShapeIndex=col, baseVisualShapeIndex=vis,
                              basePosition=list(map(float, pos)),
                              baseOrientation=pb.getQuaternionFromEuler([0, 0, float(yaw)]))
    if col >= 0:
        # the mask also admits WORLD_GROUP so that pybullet ray tests (group 1) see them
        pb.setCollisionFilterGroupMask(body, -1, group, CHAIR_GROUP | WORLD_GROUP)
    return body


def tag_quad_centre(tag, world) -> np.ndarray:
    """Where a tag's quad is drawn: on the surface of the nearest wall (its
    centre line moved by half a wall and the standoff towards the face), or
    as given when no wall is near (a landmark's tag)."""
    walls = world.wall_segments()
    facing = np.array([np.cos(tag.yaw), np.sin(tag.yaw)])
    best, foot = None, None
    for a, b in walls:
        d = b - a
        t = np.clip(np.dot(tag.at - a, d) / np.dot(d, d), 0, 1)
        q = a + t * d
        dist = np.linalg.norm(tag.at - q)
        if best is None or dist < best:
            best, foot = dist, q
    if best is not None and best <= 0.2:
        xy = foot + facing * (0.5 * world.wall_thickness + TAG_STANDOFF)
    else:
        xy = tag.at + facing * TAG_STANDOFF
    return np.array([xy[0], xy[1], tag.height])


def tag_quad_mesh(tag) -> tuple[list, list, list, list]:
    """Vertices, indices, uvs, normals of the tag's quad in its body frame
    (body frame = world axes at the quad centre). A viewer facing the tag
    sees the bitmap as printed: u grows to the viewer's right and v upwards
    (pybullet's v = 0 is the image's bottom row; a v running downwards
    mirrors the tag, and the detector never finds a mirrored tag), and both
    triangles wind counter-clockwise towards the viewer."""
    h = 0.5 * quad_edge(tag.size)
    f = np.array([np.cos(tag.yaw), np.sin(tag.yaw), 0.0])   # face normal, towards the viewer
    right = np.array([-np.sin(tag.yaw), np.cos(tag.yaw), 0.0])  # viewer's right
    up = np.array([0.0, 0.0, 1.0])
    corners = [-right * h + up * h, right * h + up * h, right * h - up * h, -right * h - up * h]  # tl tr br bl
    uvs = [[0, 1], [1, 1], [1, 0], [0, 0]]
    indices = [0, 3, 2, 0, 2, 1]  # tl-bl-br, tl-br-tr: counter-clockwise seen along -f
    return [c.tolist() for c in corners], indices, uvs, [f.tolist()] * 4


#: the 12 triangles of a box whose corners are numbered as in box_corners, counter-clockwise seen from outside
BOX_TRIANGLES = ((0, 2, 1), (0, 3, 2), (4, 5, 6), (4, 6, 7), (0, 1, 5), (0, 5, 4), (1, 2, 6), (1, 6, 5),
                 (2, 3, 7), (2, 7, 6), (3, 0, 4), (3, 4, 7))


def box_corners(centre, half, yaw: float) -> np.ndarray:
    """(8, 3) corners of a box turned by yaw about z: the bottom face's four
    counter-clockwise from (-x, -y), then the top face's."""
    c, s = np.cos(yaw), np.sin(yaw)
    xy = np.array([(-1, -1), (1, -1), (1, 1), (-1, 1)], float) * half[:2]
    xy = xy @ np.array([[c, s], [-s, c]]) + centre[:2]
    z = np.array([centre[2] - half[2], centre[2] + half[2]])
    return np.concatenate([np.column_stack([xy, np.full(4, zk)]) for zk in z])


def build_collision_world(pb, world) -> int:
    """Collision shapes only, for a headless physics client: the floor plane
    and ONE static concave triangle mesh holding every wall and landmark box
    (12 triangles each). Bullet then tests the chair against one body
    through the mesh's bounding-volume tree, which costs a step no more than
    the floor alone; compound bodies of 16 boxes (pybullet's limit per shape
    array), whose bounds span the building, cost 2.3 times as much, one body
    per box 3.7 times (benchmarks/sim_rtf.py, stata_lobby). Returns the
    floor's body id."""
    t, H = world.wall_thickness, world.wall_height
    boxes = []
    for a, b in world.wall_segments():
        d = b - a
        mid = 0.5 * (a + b)
        boxes.append(box_corners(np.array([mid[0], mid[1], H / 2]), np.array([np.linalg.norm(d) / 2, t / 2, H / 2]),
                                 float(np.arctan2(d[1], d[0]))))
    for lm in world.landmarks:
        boxes.append(box_corners(np.array([lm.at[0], lm.at[1], 0.5 * lm.size[2]]), 0.5 * lm.size, float(lm.yaw)))
    floor = _world_body(pb, pb.createCollisionShape(pb.GEOM_PLANE), -1, [0, 0, 0], group=FLOOR_GROUP)
    if boxes:
        vertices = np.concatenate(boxes)
        indices = (np.arange(len(boxes))[:, None, None] * 8 + np.array(BOX_TRIANGLES)[None]).ravel()
        mesh = pb.createCollisionShape(pb.GEOM_MESH, vertices=vertices.tolist(), indices=indices.tolist(),
                                       flags=pb.GEOM_FORCE_CONCAVE_TRIMESH)
        _world_body(pb, mesh, -1, [0, 0, 0])
    return floor


def build_scene(pb, world, textures: Path | None = None) -> Scene:
    textures = textures or cache_dir() / "textures"
    lo, hi = world.bounds()
    centre, ext = 0.5 * (lo + hi), 0.5 * (hi - lo) + 2.0
    # A plane without a visual of its own would be drawn by the renderer as
    # an endless plane, at several ms per frame; the floor's visual is one box.
    floor_col = pb.createCollisionShape(pb.GEOM_PLANE)
    floor_vis = pb.createVisualShape(pb.GEOM_BOX, halfExtents=[ext[0], ext[1], 0.005],
                                     visualFramePosition=[centre[0], centre[1], -0.005],
                                     rgbaColor=FLOOR_RGBA)
    scene = Scene(floor=_world_body(pb, floor_col, floor_vis, [0, 0, 0], group=FLOOR_GROUP))

    t, H = world.wall_thickness, world.wall_height
    for a, b in world.wall_segments():
        d = b - a
        L = float(np.linalg.norm(d))
        half = [L / 2, t / 2, H / 2]
        col = pb.createCollisionShape(pb.GEOM_BOX, halfExtents=half)
        vis = pb.createVisualShape(pb.GEOM_BOX, halfExtents=half, rgbaColor=WALL_RGBA)
        mid = 0.5 * (a + b)
        scene.walls.append(_world_body(pb, col, vis, [mid[0], mid[1], H / 2], np.arctan2(d[1], d[0])))

    for lm in world.landmarks:
        half = (0.5 * lm.size).tolist()
        col = pb.createCollisionShape(pb.GEOM_BOX, halfExtents=half)
        vis = pb.createVisualShape(pb.GEOM_BOX, halfExtents=half, rgbaColor=LANDMARK_RGBA)
        scene.landmarks[lm.id] = _world_body(pb, col, vis, [lm.at[0], lm.at[1], half[2]], lm.yaw)

    for tag in world.tags():
        verts, idx, uvs, normals = tag_quad_mesh(tag)
        vis = pb.createVisualShape(pb.GEOM_MESH, vertices=verts, indices=idx, uvs=uvs, normals=normals,
                                   rgbaColor=[1, 1, 1, 1])
        centre3 = tag_quad_centre(tag, world)
        body = _world_body(pb, -1, vis, centre3)
        tex = pb.loadTexture(str(texture_file(tag.id, textures)))
        pb.changeVisualShape(body, -1, textureUniqueId=tex, rgbaColor=[1, 1, 1, 1])
        scene.tags[tag.id] = body
        scene.tag_centres[tag.id] = centre3
    return scene
