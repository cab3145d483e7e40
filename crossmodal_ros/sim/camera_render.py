"""Front camera renderer: per-pixel ray cast (ground plane + boxes) giving an RGB image and a
Cityscapes-train-id label image that agree exactly with the geometry.

Pixel (row r, col c) is the ray through image point (u, v) = (c, r): integer coordinates are
pixel centres, as in ``core.camera.PinholeCamera.project``.

Lit vehicle lamps (``BoxSet.lamps``: brake lights on the rear face, turn indicators at the four
corners of the signalled side) are painted into the RGB image only: the label image, the LiDAR
and the tracks do not carry them (a camera-only cue).
"""

from __future__ import annotations

import numpy as np

from crossmodal_ros.core.camera import PinholeCamera
from crossmodal_ros.core.types import CITYSCAPES_TRAIN_IDS
from crossmodal_ros.sim.boxes import LAMP_BRAKE, LAMP_LEFT, LAMP_RIGHT, BoxSet
from crossmodal_ros.sim.raycast import cast_box_into, cast_ground, hit_normals
from crossmodal_ros.sim.world import GroundRaster

SKY = CITYSCAPES_TRAIN_IDS["sky"]
SUN_DIR = np.array([0.35, 0.25, 0.9]) / np.linalg.norm([0.35, 0.25, 0.9])
MAX_GROUND_M = 300.0
MAX_BOX_M = 160.0
BRAKE_RGB = np.array([255.0, 24.0, 24.0], np.float32)
INDICATOR_RGB = np.array([255.0, 165.0, 0.0], np.float32)
#: Lamp geometry in the box frame: height band above the box bottom (m), brake lamp width from
#: the side (m), indicator size from the corner along the length and the width (m).
LAMP_Z_M = (0.55, 0.95)
BRAKE_LAMP_W_M = 0.5
INDICATOR_L_M, INDICATOR_W_M = 0.35, 0.3


def paint_lamps(rgb_px: np.ndarray, hit_pts: np.ndarray, box_idx: np.ndarray, boxes: BoxSet) -> None:
    """In place: colour the pixels (rows of ``rgb_px``, hit points ``hit_pts`` (P, 3) odom on
    boxes ``box_idx``) that fall on a lit lamp of their box."""
    lamps = boxes.lamps[box_idx]
    lit = lamps != 0
    if not lit.any():
        return
    b = box_idx[lit]
    c, s = np.cos(boxes.yaw_rad[b]), np.sin(boxes.yaw_rad[b])
    rel = hit_pts[lit] - boxes.centre_m[b]
    x = c * rel[:, 0] + s * rel[:, 1]
    y = -s * rel[:, 0] + c * rel[:, 1]
    half = boxes.half_extent_m[b]
    z = rel[:, 2] + half[:, 2]
    band = (z > LAMP_Z_M[0]) & (z < LAMP_Z_M[1])
    rear = x < -half[:, 0] + 0.05
    brake = band & rear & (np.abs(y) > half[:, 1] - BRAKE_LAMP_W_M) & ((lamps[lit] & LAMP_BRAKE) != 0)
    corner = band & (np.abs(x) > half[:, 0] - INDICATOR_L_M)
    left = corner & (y > half[:, 1] - INDICATOR_W_M) & ((lamps[lit] & LAMP_LEFT) != 0)
    right = corner & (y < -half[:, 1] + INDICATOR_W_M) & ((lamps[lit] & LAMP_RIGHT) != 0)
    sub = rgb_px[lit]
    sub[brake] = BRAKE_RGB
    sub[left | right] = INDICATOR_RGB
    rgb_px[lit] = sub


class CameraRenderer:
    """Renders ``camera`` (intrinsics, size; extrinsics applied per frame from the ego pose)."""

    def __init__(self, camera: PinholeCamera):
        self.camera = camera
        H, W = camera.height, camera.width
        v, u = np.mgrid[0:H, 0:W].astype(np.float64)
        Kinv = np.linalg.inv(camera.K)
        pix = np.stack([u, v, np.ones_like(u)], axis=-1)
        self.dirs_cam = pix @ Kinv.T  # (H, W, 3) optical frame, z = 1 (t is depth)
        rows = np.linspace(0.0, 1.0, H)[:, None, None]
        self.sky_rgb = np.broadcast_to((1 - rows) * np.array([110.0, 150.0, 215.0]) + rows * np.array([200.0, 215.0, 230.0]),
                                       (H, W, 3)).astype(np.float32)

    def render(self, T_odom_from_camera: np.ndarray, boxes: BoxSet, raster: GroundRaster,
               rng: np.random.Generator, brightness: float = 1.0):
        """Returns ``rgb`` (H, W, 3) uint8, ``label`` (H, W) uint8 and ``depth_m`` (H, W) (inf: sky)."""
        cam = self.camera
        R = T_odom_from_camera[:3, :3]
        origin = T_odom_from_camera[:3, 3]
        dirs = (self.dirs_cam @ R.T).astype(np.float32)
        hits = cast_ground(origin, dirs, MAX_GROUND_M)
        if boxes.count:
            corners = boxes.corners()
            Rt = R.T
            pc = (corners - origin) @ Rt.T  # (B, 8, 3) optical
            depth_c = np.linalg.norm(boxes.centre_m[:, :2] - origin[:2], axis=1)
            cand = np.nonzero(depth_c < MAX_BOX_M + np.linalg.norm(boxes.half_extent_m, axis=1))[0]
            cand = cand[np.argsort(pc[cand, :, 2].min(axis=1), kind="stable")]  # near to far
            for b in cand:
                z = pc[b, :, 2]
                if np.all(z < 0.1):
                    continue
                if np.any(z < 0.1):
                    rows, cols = slice(0, cam.height), slice(0, cam.width)
                else:
                    u = cam.K[0, 0] * pc[b, :, 0] / z + cam.K[0, 2]
                    v = cam.K[1, 1] * pc[b, :, 1] / z + cam.K[1, 2]
                    u0, u1 = int(np.floor(u.min())), int(np.ceil(u.max())) + 1
                    v0, v1 = int(np.floor(v.min())), int(np.ceil(v.max())) + 1
                    u0, v0 = max(u0, 0), max(v0, 0)
                    u1, v1 = min(u1, cam.width), min(v1, cam.height)
                    if u1 <= u0 or v1 <= v0:
                        continue
                    rows, cols = slice(v0, v1), slice(u0, u1)
                    if float(z.min()) > float(hits.t[rows, cols].max()):
                        continue  # hidden behind nearer geometry
                cast_box_into(hits, origin, dirs, boxes, int(b), rows, cols)
        H, W = cam.height, cam.width
        label = np.full((H, W), SKY, np.uint8)
        rgb = self.sky_rgb.copy()
        g = hits.ground
        if np.any(g):
            pts = origin[None, :2] + dirs[g][:, :2] * hits.t[g][:, None]
            r, c, inside = raster.cells(pts)
            label[g] = np.where(inside, raster.label[r, c], CITYSCAPES_TRAIN_IDS["terrain"])
            rgb[g] = np.where(inside[:, None], raster.colour[r, c], np.array((86, 118, 64), np.uint8))
        bh = hits.box >= 0
        if np.any(bh):
            bi = hits.box[bh]
            label[bh] = boxes.label[bi]
            shade = 0.55 + 0.45 * np.clip(hit_normals(hits, origin, dirs, boxes, bh) @ SUN_DIR, 0.0, 1.0)
            rgb[bh] = boxes.colour_rgb[bi] * shade[:, None]
            # windows / texture on buildings: darker bands by height
            hit_pts = origin + dirs[bh] * hits.t[bh][:, None]
            bld = boxes.label[bi] == CITYSCAPES_TRAIN_IDS["building"]
            band = (np.floor(hit_pts[:, 2] / 1.5) % 2 == 1) & (np.floor((hit_pts[:, 0] + hit_pts[:, 1]) / 1.2) % 2 == 0)
            rgb[bh] = np.where((bld & band)[:, None], rgb[bh] * 0.6, rgb[bh])
            if boxes.lamps is not None:
                px = rgb[bh]
                paint_lamps(px, hit_pts, bi, boxes)
                rgb[bh] = px
        hit = np.isfinite(hits.t)
        haze = (1.0 - np.exp(-np.where(hit, hits.t, 0.0) / 350.0)).astype(np.float32)
        rgb += (np.array([190.0, 200.0, 215.0], np.float32) - rgb) * haze[..., None]
        rgb *= np.float32(brightness)
        rgb += rng.standard_normal(size=rgb.shape, dtype=np.float32) * np.float32(2.5)
        depth = np.where(hit, hits.t, np.inf)
        return np.clip(rgb, 0, 255).astype(np.uint8), label, depth
