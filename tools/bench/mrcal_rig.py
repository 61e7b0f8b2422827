"""mrcal's joint multi-camera calibration of an Axcam synthetic rig.

Used by rig_vs_mrcal.py. Writes the rig's observations as mrcal's corners
cache (corners.vnl) and runs the solve of mrcal-calibrate-cameras through
mrcal's Python library (the command refuses more than 10 cameras): its
stereographic seed, then the rich lens model. On a ring whose neighbours share
only partial views at the edge of their images, that seed stalls at tens of
pixels RMS; the stages below are what it takes to converge. Needs
/usr/bin/python3 with python3-mrcal (Debian).
"""

import json
import math
import os
import re
import sys
import time

import numpy as np
import numpysane as nps
import mrcal


# ---- the observations, as mrcal's corners cache ------------------------------------------

def read_observations(path):
    with open(path) as f:
        return json.load(f)


def board_geometry(views):
    """(columns, rows, spacing) of the chart: read from the corners' X, Y."""
    xs = sorted({round(c[0], 9) for v in views for c in v["corners"]})
    ys = sorted({round(c[1], 9) for v in views for c in v["corners"]})
    steps = [b - a for a, b in zip(xs, xs[1:])] + [b - a for a, b in zip(ys, ys[1:])]
    spacing = min(steps)
    cols = int(round((xs[-1] - xs[0]) / spacing)) + 1
    rows = int(round((ys[-1] - ys[0]) / spacing)) + 1
    return cols, rows, spacing


def set_number(name):
    m = re.search(r"(\d+)$", name)
    if not m:
        raise ValueError(f"view name '{name}' does not end in a set number")
    return int(m.group(1))


def write_corners_vnl(camera_views, cols, rows, spacing, path):
    """One row per corner per image, in mrcal's grid order (X fastest); a corner
    the view does not have is '- - -'. Images are frame<set>-cam<k>.png."""
    with open(path, "w") as out:
        out.write("# filename x y level\n")
        for k, views in enumerate(camera_views):
            for v in views:
                grid = {}
                for X, Y, u, w in v["corners"]:
                    grid[(int(round(X / spacing)), int(round(Y / spacing)))] = (u, w)
                name = f"frame{set_number(v['name']):04d}-cam{k}.png"
                for j in range(rows):
                    for i in range(cols):
                        if (i, j) in grid:
                            u, w = grid[(i, j)]
                            out.write(f"{name} {u!r} {w!r} 0\n")
                        else:
                            out.write(f"{name} - - -\n")


# ---- the solve ---------------------------------------------------------------------------

def stereographic_focal(width, height, fov_deg):
    """The stereographic focal length whose image circle of fov_deg fills the
    shorter side: r = 2 f tan(theta / 2)."""
    return min(width, height) / 2 / (2 * math.tan(math.radians(fov_deg) / 4))


def splined_model(width, focal, order=3, nx=30, ny=20):
    """mrcal's recommended rich model, its spline spanning the imager's width."""
    fov_x = 2 * math.degrees(2 * math.atan(width / 2 / (2 * focal)))
    return f"LENSMODEL_SPLINED_STEREOGRAPHIC_order={order}_Nx={nx}_Ny={ny}_fov_x_deg={int(math.ceil(fov_x))}"


def log(msg):
    sys.stderr.write(msg + "\n")
    sys.stderr.flush()


def load_corners(vnl, cols, rows, ncameras):
    """mrcal's reading of the cache: observations (N, rows, cols, 3), (frame, camera)."""
    observations, frame_camera, _ = mrcal.compute_chessboard_corners(
        cols, rows, globs_per_camera=[f"frame*-cam{k}.png" for k in range(ncameras)],
        corners_cache_vnl=vnl)
    return observations, frame_camera


def solve(intrinsics, extrinsics, frames, observations, frame_camera, lensmodel, imagersizes, spacing,
          core=True, distortions=True, extrinsics_free=True, outliers=False, regularization=False):
    """One mrcal.optimize, in place; its stats."""
    icice = nps.glue(frame_camera, frame_camera[:, (1,)] - 1, axis=-1)
    return mrcal.optimize(intrinsics, extrinsics, frames, None, observations, icice, None, None, lensmodel,
                          imagersizes=imagersizes,
                          do_optimize_intrinsics_core=core,
                          do_optimize_intrinsics_distortions=distortions,
                          do_optimize_extrinsics=extrinsics_free,
                          do_optimize_frames=True,
                          do_optimize_calobject_warp=False,
                          calibration_object_spacing=spacing,
                          do_apply_outlier_rejection=outliers,
                          do_apply_regularization=regularization,
                          verbose=False)


def inner_field(observations, centre, radius):
    """The observations with every corner farther than radius px from centre
    marked missing (weight -1): the field a stereographic seed can fit."""
    out = observations.copy()
    far = np.hypot(out[..., 0] - centre[0], out[..., 1] - centre[1]) > radius
    out[far, 2] = -1.0
    return out


def monocular(k, observations, frame_camera, imagersize, focal, spacing, lensmodel, inner_radius):
    """Camera k alone: mrcal.seed_stereographic, LENSMODEL_STEREOGRAPHIC on the
    inner field, then lensmodel on every corner from it (its core held, as
    mrcal-calibrate-cameras does for splined models).
    Returns (intrinsics, {frame: rt board->camera}, rms stereographic, rms)."""
    rows = np.nonzero(frame_camera[:, 1] == k)[0]
    frames = frame_camera[rows, 0]
    fc = np.zeros((len(rows), 2), dtype=np.int32)
    fc[:, 0] = np.arange(len(rows))
    obs = observations[rows].copy()
    sizes = np.array([imagersize], dtype=np.int32)
    centre = ((imagersize[0] - 1) / 2, (imagersize[1] - 1) / 2)
    inner = inner_field(obs, centre, inner_radius)
    intrinsics, extrinsics, board = mrcal.seed_stereographic(
        imagersizes=sizes, focal_estimate=[focal], indices_frame_camera=fc,
        observations=inner, object_spacing=spacing)
    solve(intrinsics, extrinsics, board, inner, fc, "LENSMODEL_STEREOGRAPHIC", sizes, spacing, core=False, distortions=False)
    seed = solve(intrinsics, extrinsics, board, inner, fc, "LENSMODEL_STEREOGRAPHIC", sizes, spacing, distortions=False)
    intrinsics = expand_intrinsics(intrinsics, lensmodel)
    stats = solve(intrinsics, extrinsics, board, obs, fc, lensmodel, sizes, spacing, core=False,
                  outliers=True, regularization=True)
    return (intrinsics[0], {int(f): board[i] for i, f in enumerate(frames)},
            seed["rms_reproj_error__pixels"], stats["rms_reproj_error__pixels"])


def expand_intrinsics(intrinsics, lensmodel):
    """A stereographic core with lensmodel's other parameters near 0 (as
    mrcal-calibrate-cameras starts its rich model)."""
    rng = np.random.default_rng(0)
    extra = mrcal.lensmodel_num_params(lensmodel) - intrinsics.shape[-1]
    return nps.glue(intrinsics, (rng.random((len(intrinsics), extra)) - 0.5) * 2e-6, axis=-1)


def chain_cameras(board_in_camera, corners_in):
    """rt reference(cam0)->camera k for every camera, along a spanning tree of
    shared frames from cam0 (most shared frames first); each edge from the frame
    both cameras see most of."""
    n = len(board_in_camera)
    cam_from_ref = {0: mrcal.identity_rt()}
    while len(cam_from_ref) < n:
        best = None
        for a in cam_from_ref:
            for b in range(n):
                if b in cam_from_ref:
                    continue
                shared = set(board_in_camera[a]) & set(board_in_camera[b])
                if shared and (best is None or len(shared) > best[0]):
                    best = (len(shared), a, b, shared)
        if best is None:
            raise RuntimeError("mrcal seed: cameras " + str(sorted(set(range(n)) - set(cam_from_ref))) +
                               " share no frame with cam0's group")
        _, a, b, shared = best
        f = max(shared, key=lambda f: min(corners_in[a][f], corners_in[b][f]))
        # b <- board <- a <- ref
        b_from_a = mrcal.compose_rt(board_in_camera[b][f], mrcal.invert_rt(board_in_camera[a][f]))
        cam_from_ref[b] = mrcal.compose_rt(b_from_a, cam_from_ref[a])
    return np.array([cam_from_ref[k] for k in range(n)])


def frames_in_reference(board_in_camera, corners_in, cam_from_ref, nframes):
    """rt board->reference of every frame, from the camera that sees most of it."""
    out = np.zeros((nframes, 6))
    for f in range(nframes):
        k = max((k for k in range(len(board_in_camera)) if f in board_in_camera[k]),
                key=lambda k: corners_in[k][f])
        out[f] = mrcal.compose_rt(mrcal.invert_rt(cam_from_ref[k]), board_in_camera[k][f])
    return out


def stereographic_seed(k, observations, frame_camera, imagersize, focal, spacing):
    """Camera k alone, LENSMODEL_STEREOGRAPHIC from mrcal.seed_stereographic
    (geometry, then the core). Returns (intrinsics, {frame: rt board->camera}, rms)."""
    rows = np.nonzero(frame_camera[:, 1] == k)[0]
    fc = np.zeros((len(rows), 2), dtype=np.int32)
    fc[:, 0] = np.arange(len(rows))
    obs = observations[rows].copy()
    sizes = np.array([imagersize], dtype=np.int32)
    intrinsics, extrinsics, board = mrcal.seed_stereographic(
        imagersizes=sizes, focal_estimate=[focal], indices_frame_camera=fc,
        observations=obs, object_spacing=spacing)
    solve(intrinsics, extrinsics, board, obs, fc, "LENSMODEL_STEREOGRAPHIC", sizes, spacing, core=False, distortions=False)
    stats = solve(intrinsics, extrinsics, board, obs, fc, "LENSMODEL_STEREOGRAPHIC", sizes, spacing, distortions=False)
    frames = frame_camera[rows, 0]
    return intrinsics[0], {int(f): board[i] for i, f in enumerate(frames)}, stats["rms_reproj_error__pixels"]


def corner_counts(observations, frame_camera, ncameras):
    counts = [{} for _ in range(ncameras)]
    for i, (f, k) in enumerate(frame_camera):
        counts[k][int(f)] = int((observations[i, :, :, 2] > 0).sum())
    return counts


def calibrate(observations_docs, vnl, inner_radius, lensmodel=None):
    """The whole mrcal calibration of the rig, stage by stage (each timed):
    the corners cache, a stereographic seed of each camera alone on the inner
    field, the cameras chained through shared frames, a joint stereographic
    solve on the inner field, then the rich model on every corner (core held,
    outlier rejection and regularization on: mrcal-calibrate-cameras' last solve)."""
    n = len(observations_docs)
    views = [d["views"] for d in observations_docs]
    width, height = observations_docs[0]["image_width"], observations_docs[0]["image_height"]
    cols, rows, spacing = board_geometry([v for vs in views for v in vs])
    focal = stereographic_focal(width, height, 185)
    lensmodel = lensmodel or splined_model(width, focal)
    sizes = np.array([[width, height]] * n, dtype=np.int32)
    stages = []

    def stage(name, seconds, rms):
        stages.append({"stage": name, "seconds": seconds, "rms_px": rms})
        log(f"mrcal: {name}: {seconds:.2f} s, RMS {rms:.3f} px")

    t = time.monotonic()
    write_corners_vnl(views, cols, rows, spacing, vnl)
    observations, frame_camera = load_corners(vnl, cols, rows, n)
    missing = int(np.sum(observations[..., 2] <= 0))
    stage("corners.vnl written and read", time.monotonic() - t, float("nan"))

    t = time.monotonic()
    inner = inner_field(observations, ((width - 1) / 2, (height - 1) / 2), inner_radius)
    seeds = [stereographic_seed(k, inner, frame_camera, (width, height), focal, spacing) for k in range(n)]
    stage(f"stereographic seed per camera, r < {inner_radius:g} px", time.monotonic() - t,
          float(np.sqrt(np.mean([s[2] ** 2 for s in seeds]))))

    t = time.monotonic()
    counts = corner_counts(inner, frame_camera, n)
    boards = [s[1] for s in seeds]
    cam_from_ref = chain_cameras(boards, counts)
    frames = frames_in_reference(boards, counts, cam_from_ref, int(frame_camera[:, 0].max()) + 1)
    intrinsics = np.array([s[0] for s in seeds])
    extrinsics = cam_from_ref[1:].copy()
    s = solve(intrinsics, extrinsics, frames, inner, frame_camera, "LENSMODEL_STEREOGRAPHIC", sizes, spacing,
              distortions=False, outliers=True)
    stage("joint stereographic, inner field", time.monotonic() - t, s["rms_reproj_error__pixels"])

    t = time.monotonic()
    intrinsics = expand_intrinsics(intrinsics, lensmodel)
    s = solve(intrinsics, extrinsics, frames, observations, frame_camera, lensmodel, sizes, spacing,
              core=not lensmodel.startswith("LENSMODEL_SPLINED"), outliers=True, regularization=True)
    stage("joint " + lensmodel.replace("LENSMODEL_", ""), time.monotonic() - t, s["rms_reproj_error__pixels"])

    cam_from_ref = np.concatenate([mrcal.identity_rt()[None, :], extrinsics])
    return {"lensmodel": lensmodel, "model": "mrcal " + lensmodel.replace("LENSMODEL_", ""),
            "intrinsics": intrinsics, "cam_from_ref": cam_from_ref, "stages": stages,
            "mre_array_px": mean_camera_rms(intrinsics, cam_from_ref, frames, observations, frame_camera,
                                            lensmodel, cols, rows, spacing),
            "outliers": int(np.sum(observations[..., 2] <= 0)) - missing, "rms_px": s["rms_reproj_error__pixels"]}


def mean_camera_rms(intrinsics, cam_from_ref, frames, observations, frame_camera, lensmodel, cols, rows, spacing):
    """Each camera's RMS reprojection error over its inlier corners (as Axcam's
    MRE in the array), averaged over the cameras."""
    board = mrcal.ref_calibration_object(cols, rows, spacing)
    sq = [[] for _ in range(len(intrinsics))]
    for i, (f, k) in enumerate(frame_camera):
        p = mrcal.transform_point_rt(cam_from_ref[k], mrcal.transform_point_rt(frames[f], board))
        q = mrcal.project(p, lensmodel, intrinsics[k])
        ok = observations[i, :, :, 2] > 0
        sq[k] += list(np.sum((q - observations[i, :, :, :2]) ** 2, axis=-1)[ok])
    return float(np.mean([np.sqrt(np.mean(s)) for s in sq if s]))
