#!/usr/bin/env python3
"""Peer warps for warp-bench: run each peer tool on a scene folder.

Usage: python3 peers.py SCENE_DIR
SCENE_DIR holds curves.json (the scene's curves, source and target) and
ramp.png (the 16-bit coordinate ramp). For each peer this writes
peer-NAME.png (the warped ramp, 16-bit) and peer-NAME.json (its times);
warp-bench measures every PNG with the same code as its own results.
Install the peers first with setup-peers.sh (the benchmark's setup step).

Every peer gets the same correspondences: points along each target curve
paired with the source point at the same normalised arc length (as Restyle
pairs them), plus fixed points along the image border.
"""
import json
import os
import shutil
import subprocess
import sys
import time

import numpy as np


def bezier_chain(points, n=400):
    """Dense samples of a cubic Bezier chain."""
    p = np.asarray(points, dtype=float)
    out = []
    for s in range(0, len(p) - 1, 3):
        p0, p1, p2, p3 = p[s : s + 4]
        t = np.linspace(0.0, 1.0, n, endpoint=(s + 4 == len(p)))[:, None]
        out.append(((1 - t) ** 3) * p0 + 3 * ((1 - t) ** 2) * t * p1 + 3 * (1 - t) * t * t * p2 + t**3 * p3)
    return np.vstack(out)


def at_fraction(samples, u):
    d = np.r_[0.0, np.cumsum(np.linalg.norm(np.diff(samples, axis=0), axis=1))]
    s = u * d[-1]
    return np.stack([np.interp(s, d, samples[:, 0]), np.interp(s, d, samples[:, 1])], axis=1)


def correspondences(curves, spacing, width, height, border_step):
    src, dst = [], []
    for c in curves:
        s = bezier_chain(c["source"])
        t = bezier_chain(c.get("target", c["source"]))
        length = np.linalg.norm(np.diff(t, axis=0), axis=1).sum()
        u = np.linspace(0.0, 1.0, max(2, int(length / spacing) + 1))
        src.append(at_fraction(s, u))
        dst.append(at_fraction(t, u))
    xs = np.arange(0.0, width + 1e-9, border_step)
    ys = np.arange(0.0, height + 1e-9, border_step)
    border = np.vstack(
        [np.c_[xs, np.zeros_like(xs)], np.c_[xs, np.full_like(xs, height)], np.c_[np.zeros_like(ys), ys], np.c_[np.full_like(ys, width), ys]]
    )
    src.append(border)
    dst.append(border)
    src, dst = np.vstack(src), np.vstack(dst)
    # Shared endpoints and border corners appear twice; interpolators
    # (thin-plate splines above all) need distinct points.
    _, keep = np.unique(np.round(dst, 3), axis=0, return_index=True)
    keep = np.sort(keep)
    return src[keep], dst[keep]


def read_ramp(path):
    import cv2

    return cv2.imread(path, cv2.IMREAD_UNCHANGED)  # BGR order, uint16; written back the same way


def write(path, img):
    import cv2

    cv2.imwrite(path, img)


def remap(img, map_x, map_y):
    """Bilinear read of img at source pixel-centre coordinates (x, y)."""
    import cv2

    return cv2.remap(img, (map_x - 0.5).astype(np.float32), (map_y - 0.5).astype(np.float32), cv2.INTER_LINEAR, borderMode=cv2.BORDER_REPLICATE)


def run_imagemagick(scene, curves, w, h, out):
    exe = shutil.which("magick") or ("/usr/bin/convert" if os.path.exists("/usr/bin/convert") else None)
    if exe is None:
        return {"note": "ImageMagick not installed (run setup-peers.sh)"}
    src, dst = correspondences(curves, 8.0, w, h, 100.0)
    args = " ".join(f"{a:.2f},{b:.2f} {c:.2f},{d:.2f}" for (a, b), (c, d) in zip(src, dst))
    cmd = [exe, os.path.join(scene, "ramp.png"), "-virtual-pixel", "edge", "-distort", "Shepards", args, "-depth", "16", out]
    t = time.perf_counter()
    subprocess.run(cmd, check=True)
    return {"total_ms": (time.perf_counter() - t) * 1e3, "points": len(src), "note": "wall time of the convert process, PNG I/O included"}


def run_tps(scene, curves, w, h, out):
    from scipy.interpolate import RBFInterpolator
    from scipy.ndimage import map_coordinates

    ramp = read_ramp(os.path.join(scene, "ramp.png"))
    src, dst = correspondences(curves, 4.0, w, h, 50.0)
    t = time.perf_counter()
    rbf = RBFInterpolator(dst, src, kernel="thin_plate_spline")
    step = 4
    gx, gy = np.meshgrid(np.arange(0, w + step, step, dtype=float), np.arange(0, h + step, step, dtype=float))
    coarse = rbf(np.c_[gx.ravel(), gy.ravel()]).reshape(gx.shape + (2,))
    t_solve = time.perf_counter()
    # Bilinear upsampling of the coarse map to pixel centres.
    px = (np.arange(w) + 0.5) / step
    py = (np.arange(h) + 0.5) / step
    yy, xx = np.meshgrid(py, px, indexing="ij")
    map_x = map_coordinates(coarse[..., 0], [yy, xx], order=1)
    map_y = map_coordinates(coarse[..., 1], [yy, xx], order=1)
    warped = remap(ramp, map_x, map_y)
    t_end = time.perf_counter()
    write(out, warped)
    return {"solve_ms": (t_solve - t) * 1e3, "resample_ms": (t_end - t_solve) * 1e3, "total_ms": (t_end - t) * 1e3, "points": len(src), "note": "map on a 4 px grid, upsampled"}


def run_libigl(scene, curves, w, h, out):
    import igl
    from scipy.interpolate import LinearNDInterpolator
    from scipy.spatial import Delaunay

    ramp = read_ramp(os.path.join(scene, "ramp.png"))
    src, dst = correspondences(curves, 1.0, w, h, 4.0)
    t = time.perf_counter()
    gx, gy = np.meshgrid(np.arange(0.0, w + 1e-9, 4.0), np.arange(0.0, h + 1e-9, 4.0))
    grid = np.c_[gx.ravel(), gy.ravel()]
    # Drop grid points too close to constraint points (degenerate triangles).
    from scipy.spatial import cKDTree

    near = cKDTree(dst).query(grid, k=1)[0] < 1.0
    verts = np.vstack([dst, grid[~near]])
    tri = Delaunay(verts)
    faces = tri.simplices.astype(np.int64)
    b = np.arange(len(dst), dtype=np.int64)
    bc = src.astype(float)
    V = verts.astype(float)
    try:
        W = igl.harmonic(V, faces, b, bc, 1)
    except Exception:
        W = igl.harmonic(np.c_[V, np.zeros(len(V))], faces, b, bc, 1)
    t_solve = time.perf_counter()
    interp = LinearNDInterpolator(tri, W)
    yy, xx = np.meshgrid(np.arange(h) + 0.5, np.arange(w) + 0.5, indexing="ij")
    m = interp(np.c_[xx.ravel(), yy.ravel()]).reshape(h, w, 2)
    warped = remap(ramp, m[..., 0], m[..., 1])
    t_end = time.perf_counter()
    write(out, warped)
    return {"solve_ms": (t_solve - t) * 1e3, "resample_ms": (t_end - t_solve) * 1e3, "total_ms": (t_end - t) * 1e3, "points": len(src), "note": "harmonic on a Delaunay mesh of a 4 px grid + curve points"}


def run_remap_floor(scene, curves, w, h, out):
    import cv2

    ramp = read_ramp(os.path.join(scene, "ramp.png"))
    yy, xx = np.meshgrid(np.arange(h) + 0.5, np.arange(w) + 0.5, indexing="ij")
    map_x = (xx + 3.0 * np.sin(yy / 50.0)).astype(np.float32) - 0.5
    map_y = (yy + 3.0 * np.cos(xx / 70.0)).astype(np.float32) - 0.5
    times = []
    for _ in range(5):
        t = time.perf_counter()
        cv2.remap(ramp, map_x, map_y, cv2.INTER_LINEAR, borderMode=cv2.BORDER_REPLICATE)
        times.append((time.perf_counter() - t) * 1e3)
    return {"resample_ms": sorted(times)[2], "note": "cv2.remap alone, same image size and depth (median of 5)"}


PEERS = [
    ("imagemagick-shepards", run_imagemagick),
    ("scipy-tps", run_tps),
    ("libigl-harmonic", run_libigl),
    ("cv2-remap", run_remap_floor),
]


def main():
    scene = sys.argv[1]
    curves = json.load(open(os.path.join(scene, "curves.json")))["curves"]
    import cv2

    h, w = cv2.imread(os.path.join(scene, "ramp.png"), cv2.IMREAD_UNCHANGED).shape[:2]
    for name, fn in PEERS:
        out = os.path.join(scene, f"peer-{name}.png")
        if os.path.exists(out):
            os.remove(out)
        sys.stderr.write(f"peers.py: {os.path.basename(scene)} / {name}\n")
        try:
            info = fn(scene, curves, w, h, out)
        except Exception as e:  # a missing or failing peer is reported, not fatal
            info = {"note": f"failed: {type(e).__name__}: {e}"[:200]}
        json.dump(info, open(os.path.join(scene, f"peer-{name}.json"), "w"))


if __name__ == "__main__":
    main()
