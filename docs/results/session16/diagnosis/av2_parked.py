"""Diagnosis: where AV2's never-moving vehicles stand relative to the vehicle lanes (city frame)."""
import glob, json, sys
import numpy as np
from crossmodal_ros.data.av2 import Poses, load_tracks, CLASS_ID
for log in sys.argv[1:]:
    d = f"../shared/data/av2/sensor_logs/{log}"
    poses = Poses.load(f"{d}/city_SE3_egovehicle.feather")
    tr = load_tracks(f"{d}/annotations.feather", poses, np.zeros(3))
    m = json.load(open(glob.glob(f"{d}/map/log_map_archive_*.json")[0]))
    cl, hwid = [], []
    for s in m["lane_segments"].values():
        if s["lane_type"] != "VEHICLE":
            continue
        L = np.array([[p["x"], p["y"]] for p in s["left_lane_boundary"]]); R = np.array([[p["x"], p["y"]] for p in s["right_lane_boundary"]])
        n = max(len(L), len(R), 10); t = np.linspace(0, 1, n)
        def rs(P):
            c = np.r_[0, np.cumsum(np.linalg.norm(np.diff(P, axis=0), axis=1))]; c /= c[-1]
            return np.stack([np.interp(t, c, P[:, 0]), np.interp(t, c, P[:, 1])], -1)
        Lr, Rr = rs(L), rs(R)
        cl.append((Lr + Rr) / 2); hwid.append(np.linalg.norm(Lr - Rr, axis=1) / 2)
    C = np.concatenate(cl); H = np.concatenate(hwid)
    veh = [CLASS_ID[c] for c in ("car", "truck", "bus") if c in CLASS_ID]
    rows = []
    for tid in np.unique(tr.track_id):
        i = np.flatnonzero(tr.track_id == tid)
        if tr.class_id[i[0]] not in veh: continue
        xy = np.stack([tr.x_m[i], tr.y_m[i]], -1)
        moved = np.linalg.norm(xy - xy[0], axis=1).max()
        p = xy.mean(0); dd = np.linalg.norm(C - p, axis=1); j = dd.argmin()
        rows.append((moved, dd[j], dd[j] - H[j], np.linalg.norm(p - poses.T_city_ego[:, :2, 3], axis=1).min()))
    r = np.array(rows); st = r[r[:, 0] < 1.0]; mv = r[r[:, 0] >= 1.0]
    print(log[:8], "vehicles", len(r), "never moving", len(st))
    for name, a in (("stationary", st), ("moving", mv)):
        print(f"  {name}: dist to lane centre m: p10/50/90 {np.percentile(a[:,1],[10,50,90]).round(2)}; beyond lane edge (m) p10/50/90 {np.percentile(a[:,2],[10,50,90]).round(2)}; inside a lane {np.mean(a[:,2]<0):.2f}; min dist to ego path p50 {np.median(a[:,3]):.1f}")

# The never-moving vehicles inside a lane polygon: how far inside the lane's right boundary they
# stand, and how wide that lane is (session 16: a wide curb lane with the parked cars at its kerb).
from matplotlib.path import Path as MPath


def dist_to_polyline(p, P):
    best = 1e9
    for a, b in zip(P[:-1], P[1:]):
        ab = b - a; t = np.clip(np.dot(p - a, ab) / max(np.dot(ab, ab), 1e-9), 0, 1)
        best = min(best, np.linalg.norm(p - (a + t * ab)))
    return best


for log in sys.argv[1:]:
    d = f"../shared/data/av2/sensor_logs/{log}"
    poses = Poses.load(f"{d}/city_SE3_egovehicle.feather")
    tr = load_tracks(f"{d}/annotations.feather", poses, np.zeros(3))
    m = json.load(open(glob.glob(f"{d}/map/log_map_archive_*.json")[0]))
    polys = []
    for s in m["lane_segments"].values():
        if s["lane_type"] != "VEHICLE":
            continue
        L = np.array([[p["x"], p["y"]] for p in s["left_lane_boundary"]]); R = np.array([[p["x"], p["y"]] for p in s["right_lane_boundary"]])
        polys.append((MPath(np.concatenate([L, R[::-1]])), L, R, s))
    out = []
    for tid in np.unique(tr.track_id):
        i = np.flatnonzero(tr.track_id == tid)
        if tr.class_id[i[0]] not in (0, 1, 2):
            continue
        xy = np.stack([tr.x_m[i], tr.y_m[i]], -1)
        if np.linalg.norm(xy - xy[0], axis=1).max() >= 1.0:
            continue
        p = xy.mean(0)
        for P, L, R, s in polys:
            if P.contains_point(p):
                dr, dl = dist_to_polyline(p, R), dist_to_polyline(p, L)
                out.append((dr, dr + dl, s["right_neighbor_id"] is None, s["is_intersection"]))
                break
    a = np.array(out, dtype=float)
    print(log[:8], "in a lane:", len(a), "rightmost lane:", int(a[:, 2].sum()), "in an intersection:", int(a[:, 3].sum()),
          "centre from the right boundary p10/50/90", np.percentile(a[:, 0], [10, 50, 90]).round(2),
          "lane width p50", np.median(a[:, 1]).round(2))

# How far sideways (centre to centre) moving vehicles pass the never-moving ones: within 2 m along
# the mover's heading, the mover faster than 2 m/s, the closest approach per (mover, parked) pair.
for log in sys.argv[1:]:
    d = f"../shared/data/av2/sensor_logs/{log}"
    poses = Poses.load(f"{d}/city_SE3_egovehicle.feather")
    tr = load_tracks(f"{d}/annotations.feather", poses, np.zeros(3))
    ids = np.unique(tr.track_id[np.isin(tr.class_id, (0, 1, 2))])
    disp = {i: np.hypot(np.ptp(tr.x_m[tr.track_id == i]), np.ptp(tr.y_m[tr.track_id == i])) for i in ids}
    spos = np.array([[tr.x_m[tr.track_id == i].mean(), tr.y_m[tr.track_id == i].mean()] for i in ids if disp[i] < 1.0])
    passes = []
    for m in (i for i in ids if disp[i] >= 10.0):
        r = np.flatnonzero(tr.track_id == m)
        r = r[np.argsort(tr.stamp_ns[r])]
        xy, yaw = np.stack([tr.x_m[r], tr.y_m[r]], -1), tr.yaw_rad[r]
        speed = np.r_[0, np.hypot(*np.diff(xy, axis=0).T)] / 0.1
        for q in spos:
            rel = q - xy
            lon = rel[:, 0] * np.cos(yaw) + rel[:, 1] * np.sin(yaw)
            lat = -rel[:, 0] * np.sin(yaw) + rel[:, 1] * np.cos(yaw)
            k = (np.abs(lon) < 2.0) & (speed > 2.0)
            if k.any():
                passes.append(np.abs(lat[k]).min())
    p = np.array(passes)
    p = p[p < 6.0]
    print(log[:8], "passes within 6 m sideways:", len(p), "centre-to-centre p10/25/50/75", np.percentile(p, [10, 25, 50, 75]).round(2))
