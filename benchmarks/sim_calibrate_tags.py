"""Calibrate the `fast` tag model (sim/tag_model.py) against `full`: render
camera views from random poses, run the observer's AprilTag detector and
pose estimator on them, and fit
  - the detection curve p(L) = (1 - base_miss) / (1 + exp(-(L - edge50) / scale))
    on the shortest projected black-square edge L (px), by maximum likelihood,
    and min_edge_px, below which full never detects (0.5th percentile of
    the detected tags' L);
  - the pose-noise gains: the observed camera-frame errors divided by the
    model's first-order sigmas (robust: 1.4826 x median absolute error).
Writes sim/tag_model.json (unless --dry-run) and a PNG beside it.

    .venv/bin/python benchmarks/sim_calibrate_tags.py [--poses 400] [--renderer raycast]
"""
import argparse
import json
import math
import sys
from dataclasses import replace
from pathlib import Path

import numpy as np
from scipy.optimize import minimize
from tqdm import tqdm

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from procs.chairspec import load_chair_spec  # noqa: E402
from procs.observer.detector import TagDetector  # noqa: E402
from procs.vocab import default_registry  # noqa: E402
from sim.cameras import cameras_from_spec  # noqa: E402
from sim.floorgrid import build_grid  # noqa: E402
from sim.raycast2d import SegmentCaster, solid_outlines  # noqa: E402
from sim.scene import tag_quad_centre  # noqa: E402
from sim.tag_model import CALIBRATION_PATH, CameraRig, TagArray, TagModelParams, WorldTag, sightings  # noqa: E402
from sim.world import load_world  # noqa: E402


def rotation_angle(R):
    return math.acos(max(-1.0, min(1.0, (np.trace(R) - 1) / 2)))


def collect(world_name, n_poses, renderer_name, rng, size):
    world = load_world(world_name)
    spec = load_chair_spec()
    cams = cameras_from_spec(spec, size)
    rig = CameraRig(cams)
    tags = TagArray([WorldTag.facing(t.id, t.type, t.size, tag_quad_centre(t, world), t.yaw) for t in world.tags()])
    if renderer_name == "pybullet":
        from sim.renderer import SceneRenderer
        renderer = SceneRenderer(world)
    else:
        from sim.raycast_camera import RaycastCamera
        renderer = RaycastCamera(world, tags.tags)
    occluder = SegmentCaster(solid_outlines(world, float(np.mean([c.mount.t[2] for c in cams]))))
    grid = build_grid(world)
    rows, cols = np.nonzero(grid.free)
    everything = TagModelParams(edge50_px=-1e3, edge_scale_px=1.0, base_miss=0.0, max_view_angle_deg=89.0,
                                min_edge_px=0.0)
    detector = TagDetector()
    size_of = lambda i: default_registry().get(i).size if default_registry().get(i) else None  # noqa: E731
    out = []
    with tqdm(total=n_poses, desc=f"{world_name} ({renderer_name})", file=sys.stderr) as bar:
        while bar.n < n_poses:
            k = rng.integers(len(rows))
            x, y = grid.xy(rows[k], cols[k])
            pose = (x, y, rng.uniform(-np.pi, np.pi))
            cands = sightings(tags, rig, pose, occluder, everything)
            if not cands:
                continue
            bar.update(1)
            for cam in cams:
                mine = [s for s in cands if s.camera.channel == cam.channel]
                if not mine:
                    continue
                gray = renderer.render_gray(cam, pose)
                up = cam.mount.R.T @ np.array([0.0, 0.0, 1.0])
                found, _ = detector.detect(gray, cam.K, size_of, up)
                by_id = {t.id: t for t in found}
                for s in mine:
                    to_cam = cam.in_world(pose).t - s.tag.centre
                    angle = math.degrees(math.acos(np.clip(-s.tag.R[:, 2] @ to_cam / np.linalg.norm(to_cam), -1, 1)))
                    d = by_id.get(s.tag.id)
                    rec = {"L": s.edge_px, "angle": angle, "z": float(s.t_cam[2]), "f": cam.fx,
                           "found": d is not None}
                    if d is not None:
                        rec["err"] = (d.t_cam - s.t_cam).tolist()
                        rec["rot"] = rotation_angle(d.R_cam @ s.R_cam.T)
                        rec["margin"] = d.margin
                    out.append(rec)
    return out


def fit(records, sigma_px):
    L = np.array([r["L"] for r in records])
    y = np.array([r["found"] for r in records], float)

    def nll(theta):
        l50, log_s, logit_b = theta
        b = 1 / (1 + np.exp(-logit_b))
        p = (1 - b) / (1 + np.exp(-(L - l50) / np.exp(log_s)))
        p = np.clip(p, 1e-6, 1 - 1e-6)
        return -np.sum(y * np.log(p) + (1 - y) * np.log(1 - p))
    res = minimize(nll, x0=[9.0, np.log(1.5), -3.0], method="Nelder-Mead", options={"maxiter": 2000})
    l50, log_s, logit_b = res.x
    found = [r for r in records if r["found"]]
    z = np.array([r["z"] for r in found])
    f = np.array([r["f"] for r in found])
    Lf = np.array([r["L"] for r in found])
    err = np.array([r["err"] for r in found])
    rot = np.array([r["rot"] for r in found])
    robust = lambda v: 1.4826 * np.median(np.abs(v))  # noqa: E731
    lat = robust(err[:, :2].ravel() / (z * sigma_px / f).repeat(2))
    dep = robust(err[:, 2] / (z * sigma_px / Lf))
    # a rotation of sigma per axis has an angle of about sigma * sqrt(3) (Maxwell mean ~ 1.6 sigma)
    rotg = robust(rot / (np.sqrt(3) * sigma_px / Lf))
    margin = np.median([r["margin"] / r["L"] for r in found])
    return dict(edge50_px=float(l50), edge_scale_px=float(np.exp(log_s)), min_edge_px=float(np.percentile(Lf, 0.5)),
                base_miss=float(1 / (1 + np.exp(-logit_b))), lateral_gain=float(lat), depth_gain=float(dep),
                rotation_gain=float(rotg), margin_per_px=float(margin))


def plot(records, params, path):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    L = np.array([r["L"] for r in records])
    y = np.array([r["found"] for r in records], float)
    fig, (a, b) = plt.subplots(1, 2, figsize=(10, 4))
    bins = np.arange(0, max(40, L.max() + 2), 2)
    idx = np.digitize(L, bins)
    xs = [L[idx == i].mean() for i in np.unique(idx) if (idx == i).sum() >= 3]
    ys = [y[idx == i].mean() for i in np.unique(idx) if (idx == i).sum() >= 3]
    a.plot(xs, ys, "o", label="full (rendered + AprilTag)")
    grid = np.linspace(0, bins[-1], 200)
    a.plot(grid, (1 - params["base_miss"]) / (1 + np.exp(-(grid - params["edge50_px"]) / params["edge_scale_px"])),
           label="fast model")
    a.set_xlabel("shortest projected edge of the black square (px)")
    a.set_ylabel("detection rate")
    a.legend()
    found = [r for r in records if r["found"]]
    z = np.array([r["z"] for r in found])
    err = np.linalg.norm(np.array([r["err"] for r in found]), axis=1)
    b.semilogy(z, np.maximum(err, 1e-4), ".", ms=3)
    b.set_xlabel("tag depth in the camera (m)")
    b.set_ylabel("position error of the estimate (m)")
    fig.tight_layout()
    fig.savefig(path, dpi=120)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--worlds", nargs="+", default=["paper_office", "stata_lobby"])
    ap.add_argument("--poses", type=int, default=300, help="poses per world with a tag in view")
    ap.add_argument("--renderer", choices=["raycast", "pybullet"], default="raycast")
    ap.add_argument("--size", default="320x240")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--dry-run", action="store_true", help="print, do not write sim/tag_model.json")
    args = ap.parse_args(argv)
    size = tuple(int(v) for v in args.size.split("x"))
    rng = np.random.default_rng(args.seed)
    records = [r for w in args.worlds for r in collect(w, args.poses, args.renderer, rng, size)]
    base = TagModelParams()
    params = fit(records, base.sigma_px)
    n_found = sum(r["found"] for r in records)
    print(f"{len(records)} tag sightings, {n_found} detected ({100 * n_found / len(records):.1f} %)")
    for k, v in params.items():
        print(f"  {k} = {v:.3f}")
    if not args.dry_run:
        tuned = replace(base, **params)
        doc = {"params": tuned.to_dict(), "fitted_from": {
            "worlds": args.worlds, "renderer": args.renderer, "size": args.size, "poses_per_world": args.poses,
            "seed": args.seed, "sightings": len(records), "detected": int(n_found),
            "command": "benchmarks/sim_calibrate_tags.py " + " ".join(argv or sys.argv[1:])}}
        CALIBRATION_PATH.write_text(json.dumps(doc, indent=2) + "\n")
        png = CALIBRATION_PATH.with_suffix(".png")
        plot(records, params, png)
        print(f"wrote {CALIBRATION_PATH} and {png}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
