#!/usr/bin/python3
"""Axcam's joint rig calibration against mrcal's, on the same observations.

    /usr/bin/python3 tools/bench/rig_vs_mrcal.py [--cameras 16] [--axcam build/host/axcam] [-o DIR]

1. axcam synth --rig ring:N -o DIR (a ring of N fisheye185 cameras).
2. Axcam: axcam calibrate --rig DIR -o DIR/axcam (timed), axcam eval --rig
   --json DIR/axcam_eval.json (the array test, docs/rig.md).
3. mrcal: the same observations as DIR/corners.vnl, solved by mrcal_rig.py
   (timed, its seed stages included).
4. The array test of docs/rig.md implemented here, run on both tools' cameras;
   on Axcam's it must agree with axcam eval to 1e-3 px.
5. A table (time, camera poses against DIR/rig_truth.json, array MRE, the
   Table 2 columns) and DIR/rig_vs_mrcal.json.
Needs python3-mrcal (Debian), hence /usr/bin/python3.
"""

import argparse
import json
import os
import subprocess
import sys
import time

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import mrcal_rig  # noqa: E402
import mrcal  # noqa: E402

MIN_ANGLE_SIN = 0.01  # AXC_TRIANGULATION_MIN_ANGLE_SIN
AGREEMENT_PX = 1e-3


# ---- the cameras of the array test: rays and projections in the rig frame -----------------

class AxcamCameras:
    """A calibrated Axcam rig, through `axcam unproject/project --rig` (one batch per camera)."""

    def __init__(self, axcam, outdir, n):
        self.axcam, self.files = axcam, [os.path.join(outdir, f"cam{k}.axc") for k in range(n)]

    def _run(self, command, k, rows):
        text = "".join(" ".join(repr(float(x)) for x in r) + "\n" for r in rows)
        out = subprocess.run([self.axcam, command, self.files[k], "--rig"], input=text, capture_output=True,
                             text=True, check=True).stdout.splitlines()
        width = 6 if command == "unproject" else 2
        return np.array([[float(x) for x in line.split()[:width]] for line in out]).reshape(-1, width)

    def unproject(self, k, uv):
        r = self._run("unproject", k, uv)
        return r[:, :3], r[:, 3:]

    def project(self, k, points):
        return self._run("project", k, points)


class MrcalCameras:
    """mrcal's solved models: rt_cam_ref (reference = cam0 = the rig frame)."""

    def __init__(self, lensmodel, intrinsics, cam_from_ref):
        self.lensmodel, self.intrinsics = lensmodel, intrinsics
        self.Rt_cam_ref = [mrcal.Rt_from_rt(rt) for rt in cam_from_ref]
        self.Rt_ref_cam = [mrcal.invert_Rt(Rt) for Rt in self.Rt_cam_ref]

    def unproject(self, k, uv):
        v = mrcal.unproject(np.asarray(uv, dtype=float), self.lensmodel, self.intrinsics[k], normalize=True)
        R, t = self.Rt_ref_cam[k][:3], self.Rt_ref_cam[k][3]
        return np.tile(t, (len(v), 1)), v @ R.T

    def project(self, k, points):
        p = mrcal.transform_point_Rt(self.Rt_cam_ref[k], np.asarray(points, dtype=float))
        q = mrcal.project(p, self.lensmodel, self.intrinsics[k])
        q[p[:, 2] <= 0] = np.nan  # behind the camera: no projection
        return q


# ---- the array test (docs/rig.md, Tezaur et al. Table 2) ----------------------------------

def test_corners(test_views):
    """Per set seen by >= 3 cameras, per chart corner detected by >= 3: {camera: (u, v)}."""
    sets = {}
    for k, views in enumerate(test_views):
        for v in views:
            sets.setdefault(v["name"], {})[k] = v
    out = []
    for name in sorted(sets):
        if len(sets[name]) < 3:
            continue
        corners = {}
        for k, v in sets[name].items():
            for X, Y, u, w in v["corners"]:
                corners.setdefault((round(X * 1e6), round(Y * 1e6)), {})[k] = (u, w)
        out += [c for _, c in sorted(corners.items()) if len(c) >= 3]
    return out


def closest_point(o, d):
    """The point nearest to two lines (their common perpendicular's middle), and
    the axc_triangulate flags: near-parallel, behind either origin."""
    u = d / np.linalg.norm(d, axis=1, keepdims=True)
    w0 = o[0] - o[1]
    b = u[0] @ u[1]
    denom = 1 - b * b
    s = (b * (u[1] @ w0) - (u[0] @ w0)) / denom if denom > 0 else np.nan
    t = ((u[1] @ w0) - b * (u[0] @ w0)) / denom if denom > 0 else np.nan
    p = (o[0] + s * u[0] + o[1] + t * u[1]) / 2
    sin = np.linalg.norm(np.cross(u[0], u[1]))
    behind = any(u[i] @ (p - o[i]) < 0 for i in range(2))
    return p, sin < MIN_ANGLE_SIN, behind


def array_test(cameras, corners, neighbours):
    """Prediction errors (px) and losses over every pair, as axcam eval --rig."""
    ncam = max(max(p) for p in neighbours) + 1
    rays = {}
    for k in range(ncam):
        need = sorted({c[k] for c in corners if k in c})
        if need:
            o, d = cameras.unproject(k, need)
            rays[k] = {uv: (o[i], d[i]) for i, uv in enumerate(need)}
    lost = {"outside_valid_radius": 0, "near_parallel": 0, "behind": 0, "not_projected": 0}
    predictions = {k: [] for k in range(ncam)}  # camera -> [(point, detected uv)]
    for c in corners:
        for a, b in neighbours:
            if a not in c or b not in c:
                continue
            others = [k for k in c if k not in (a, b)]
            o = np.array([rays[a][c[a]][0], rays[b][c[b]][0]])
            d = np.array([rays[a][c[a]][1], rays[b][c[b]][1]])
            if not np.all(np.isfinite(o)) or not np.all(np.isfinite(d)):
                lost["outside_valid_radius"] += len(others)
                continue
            p, parallel, behind = closest_point(o, d)
            if parallel or behind:
                lost["near_parallel" if parallel else "behind"] += len(others)
                continue
            for k in others:
                predictions[k].append((p, c[k]))
    errors = []
    for k, pairs in predictions.items():
        if not pairs:
            continue
        q = cameras.project(k, [p for p, _ in pairs])
        for (p, uv), qk in zip(pairs, q):
            if not np.all(np.isfinite(qk)):
                lost["not_projected"] += 1
            else:
                errors.append(float(np.hypot(qk[0] - uv[0], qk[1] - uv[1])))
    return table2_stats(errors, lost)


def table2_stats(errors, lost):
    e = sorted(errors)
    n = len(e)
    out = {"count": n, "lost": sum(lost.values()), "lost_by_cause": lost}
    if n:
        out.update(max=e[-1], mean=sum(e) / n, p90=e[min(n - 1, int(0.9 * n))],
                   under_1px_pct=100.0 * sum(x < 1 for x in e) / n, over_5px_pct=100.0 * sum(x > 5 for x in e) / n)
    return out


# ---- camera poses against the truth -------------------------------------------------------

def pose_errors(fitted, truth):
    """Per camera: (rotation deg, translation mm) of the fitted camera->rig pose
    against the true one, both expressed in cam0's frame. Poses: (R 3x3, t)."""
    def in_cam0(poses):
        R0, t0 = poses[0]
        return [(R0.T @ R, R0.T @ (t - t0)) for R, t in poses]
    out = []
    for (Rf, tf), (Rt, tt) in zip(in_cam0(fitted), in_cam0(truth)):
        c = np.clip((np.trace(Rf.T @ Rt) - 1) / 2, -1, 1)
        out.append((float(np.degrees(np.arccos(c))), float(1000 * np.linalg.norm(tf - tt))))
    return out


def pose_of(entry):
    return np.array(entry["R"], dtype=float).reshape(3, 3), np.array(entry["t"], dtype=float)


# ---- the two tools ---------------------------------------------------------------------------

def timed(command):
    t0 = time.monotonic()
    r = subprocess.run(command, capture_output=True, text=True)
    if r.returncode != 0:
        sys.exit(f"rig_vs_mrcal: {' '.join(command)} failed (exit {r.returncode}):\n{r.stdout}{r.stderr}")
    return time.monotonic() - t0, r.stdout


def run_axcam(axcam, data, n):
    seconds, _ = timed([axcam, "calibrate", "--rig", data, "-o", os.path.join(data, "axcam")])
    eval_json = os.path.join(data, "axcam_eval.json")
    timed([axcam, "eval", "--rig", os.path.join(data, "axcam"), "--truth", data, "--json", eval_json])
    with open(os.path.join(data, "axcam", "rig_report.json")) as f:
        report = json.load(f)
    with open(eval_json) as f:
        evaluation = json.load(f)
    return {"seconds": seconds, "model": "axcam " + report["model"],
            "poses": [pose_of(c["pose"]) for c in report["cameras"]],
            "mre_array_px": float(np.mean([c["mre_array_px"] for c in report["cameras"]])),
            "eval": evaluation, "cameras": AxcamCameras(axcam, os.path.join(data, "axcam"), n)}


def run_mrcal(data, n, inner_radius):
    views = [mrcal_rig.read_observations(os.path.join(data, f"cam{k}", "observations.json")) for k in range(n)]
    t0 = time.monotonic()
    result = mrcal_rig.calibrate(views, os.path.join(data, "corners.vnl"), inner_radius)
    result["seconds"] = time.monotonic() - t0
    result["poses"] = [(Rt[:3].T, -Rt[:3].T @ Rt[3]) for Rt in (mrcal.Rt_from_rt(rt) for rt in result["cam_from_ref"])]
    result["cameras"] = MrcalCameras(result["lensmodel"], result["intrinsics"], result["cam_from_ref"])
    return result


# ---- the comparison --------------------------------------------------------------------------

def check_against_axcam_eval(mine, theirs):
    """This script's array test on Axcam's cameras against axcam eval's numbers:
    True when they agree (average and 90th percentile to AGREEMENT_PX; the max to
    AGREEMENT_PX or 1e-4 of itself, as axc_triangulate works in float and the
    largest error comes from the worst-conditioned pair; same counts)."""
    print("array test, Axcam's cameras:   this script       axcam eval --rig")
    ok = True
    for key in ("max", "mean", "p90"):
        d = abs(mine[key] - theirs[key])
        tolerance = max(AGREEMENT_PX, 1e-4 * theirs[key]) if key == "max" else AGREEMENT_PX
        ok = ok and d <= tolerance
        print(f"  {key:<6}                    {mine[key]:12.6f}   {theirs[key]:12.6f}   (diff {d:.2e} px)")
    for key in ("count", "under_1px_pct", "over_5px_pct"):
        print(f"  {key:<14}            {mine[key]:12.4f}   {theirs[key]:12.4f}")
    theirs_lost = sum(theirs["lost"].values())
    print(f"  lost                      {mine['lost']:12d}   {theirs_lost:12d}")
    ok = ok and mine["count"] == theirs["count"] and mine["lost"] == theirs_lost
    if not ok:
        print("rig_vs_mrcal: the array test here and axcam eval --rig DISAGREE", file=sys.stderr)
    return ok


def row(tool, r, truth):
    errs = pose_errors(r["poses"], truth)
    t = r["array"]
    return {"tool": tool, "model": r["model"], "seconds": r["seconds"],
            "rotation_deg_mean": float(np.mean([e[0] for e in errs[1:]])),
            "rotation_deg_max": max(e[0] for e in errs), "translation_mm_mean": float(np.mean([e[1] for e in errs[1:]])),
            "translation_mm_max": max(e[1] for e in errs), "mre_array_px": r["mre_array_px"],
            "array_test": {k: v for k, v in t.items()}}


def print_table(rows):
    print()
    print(f"{'tool':<7} {'wall s':>8} {'rot deg':>15} {'trans mm':>15} {'MRE px':>7} "
          f"{'max':>7} {'average':>8} {'90th':>6} {'<1px %':>7} {'>5px %':>7} {'count':>6} {'lost':>5}  model")
    print(f"{'':<7} {'':>8} {'mean / max':>15} {'mean / max':>15}")
    for r in rows:
        a = r["array_test"]
        print(f"{r['tool']:<7} {r['seconds']:8.2f} {r['rotation_deg_mean']:7.4f}/{r['rotation_deg_max']:<7.4f} "
              f"{r['translation_mm_mean']:7.3f}/{r['translation_mm_max']:<7.3f} {r['mre_array_px']:7.3f} "
              f"{a.get('max', float('nan')):7.3f} {a.get('mean', float('nan')):8.3f} {a.get('p90', float('nan')):6.3f} "
              f"{a.get('under_1px_pct', float('nan')):7.2f} {a.get('over_5px_pct', float('nan')):7.2f} "
              f"{a['count']:6d} {a['lost']:5d}  {r['model']}")


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--cameras", type=int, default=16, help="cameras on the ring (16; 6 for a quick run)")
    ap.add_argument("--axcam", default="build/host/axcam")
    ap.add_argument("-o", "--out", default="build/bench/rig_vs_mrcal")
    ap.add_argument("--seed", default="1", help="axcam synth --seed")
    ap.add_argument("--inner-radius", type=float, default=700.0,
                    help="px from the image centre: the field of mrcal's stereographic seed (700)")
    args = ap.parse_args()
    data = os.path.join(args.out, f"ring{args.cameras}")
    subprocess.run(["rm", "-rf", data], check=True)
    synth = [args.axcam, "synth", "--rig", f"ring:{args.cameras}", "--seed", args.seed, "-o", data]
    print("$", " ".join(synth))
    timed(synth)
    n = args.cameras
    with open(os.path.join(data, "rig_truth.json")) as f:
        truth_doc = json.load(f)
    truth = [pose_of(c) for c in truth_doc["cameras"]]
    neighbours = [tuple(p) for p in truth_doc["neighbours"]]
    test = [mrcal_rig.read_observations(os.path.join(data, f"cam{k}", "test_observations.json"))["views"]
            for k in range(n)]
    corners = test_corners(test)

    print(f"$ {args.axcam} calibrate --rig {data} -o {data}/axcam; {args.axcam} eval --rig {data}/axcam --truth {data} --json ...")
    ax = run_axcam(args.axcam, data, n)
    ax["array"] = array_test(ax["cameras"], corners, neighbours)
    agrees = check_against_axcam_eval(ax["array"], ax["eval"]["array_test"])

    print("mrcal: joint calibration (mrcal_rig.py) ...")
    mr = run_mrcal(data, n, args.inner_radius)
    mr["array"] = array_test(mr["cameras"], corners, neighbours)
    print(f"  mrcal: {mr['outliers']} corners rejected as outliers, RMS {mr['rms_px']:.3f} px")
    for stage in mr["stages"]:
        print(f"  mrcal {stage['stage']:<44} {stage['seconds']:8.2f} s  RMS {stage['rms_px']:.3f} px")

    rows = [row("axcam", ax, truth), row("mrcal", mr, truth)]
    print_table(rows)
    floor = ax["eval"].get("floor", {})
    if floor:
        print(f"floor (true cameras)  max {floor['max']:.3f}  average {floor['mean']:.3f}  90th {floor['p90']:.3f}"
              f"  <1px {floor['under_1px_pct']:.2f} %  >5px {floor['over_5px_pct']:.2f} %")
    ratio = mr["seconds"] / ax["seconds"]
    print(f"wall time mrcal / axcam: {ratio:.2f}")
    out = {"cameras": n, "data": data, "rows": rows, "floor": floor, "time_ratio_mrcal_over_axcam": ratio,
           "mrcal_stages": mr["stages"],
           "mrcal_outliers": mr["outliers"], "array_test_agrees_with_axcam_eval": agrees}
    with open(os.path.join(data, "rig_vs_mrcal.json"), "w") as f:
        json.dump(out, f, indent=2)
    print(f"wrote {os.path.join(data, 'rig_vs_mrcal.json')}")
    if not agrees:
        sys.exit(1)


if __name__ == "__main__":
    main()
