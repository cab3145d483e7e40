"""Oriented boxes (yaw only) in the odom frame and vectorised ray-box intersection.

Both the LiDAR and the camera renderer cast rays against the same boxes, so the label image,
the RGB image and the point cloud agree on geometry.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

#: ``BoxSet.lamps`` bits: brake lights, left and right turn indicators (lit at this instant).
LAMP_BRAKE = 1
LAMP_LEFT = 2
LAMP_RIGHT = 4


@dataclass(frozen=True)
class BoxSet:
    """B boxes: ``centre_m`` (B, 3) odom, ``yaw_rad`` (B,), ``half_extent_m`` (B, 3) half of
    length/width/height, ``label`` (B,) Cityscapes train id, ``colour_rgb`` (B, 3) float 0..255,
    ``reflectivity`` (B,) LiDAR intensity scale 0..1, ``source_id`` (B,) agent id or -1,
    ``lamps`` (B,) uint8 bit mask of lit lamps (``LAMP_*``; seen by the RGB camera only) or None
    (none lit)."""

    centre_m: np.ndarray
    yaw_rad: np.ndarray
    half_extent_m: np.ndarray
    label: np.ndarray
    colour_rgb: np.ndarray
    reflectivity: np.ndarray
    source_id: np.ndarray
    lamps: np.ndarray | None = None

    @property
    def count(self) -> int:
        return int(self.yaw_rad.shape[0])

    @staticmethod
    def empty() -> "BoxSet":
        return BoxSet(np.zeros((0, 3)), np.zeros(0), np.zeros((0, 3)), np.zeros(0, np.uint8),
                      np.zeros((0, 3)), np.zeros(0), np.zeros(0, np.int64))

    @staticmethod
    def concat(sets: list["BoxSet"]) -> "BoxSet":
        fields = [np.concatenate([getattr(s, f) for s in sets], axis=0) for f in
                  ("centre_m", "yaw_rad", "half_extent_m", "label", "colour_rgb", "reflectivity", "source_id")]
        lamps = None
        if any(s.lamps is not None for s in sets):
            lamps = np.concatenate([s.lamps if s.lamps is not None else np.zeros(s.count, np.uint8) for s in sets])
        return BoxSet(*fields, lamps=lamps)

    def footprint_corners(self) -> np.ndarray:
        """(B, 4, 2) footprint corners in odom (m), counter-clockwise."""
        c, s = np.cos(self.yaw_rad), np.sin(self.yaw_rad)
        signs = np.array([[1, 1], [-1, 1], [-1, -1], [1, -1]], dtype=np.float64)
        local = signs[None] * self.half_extent_m[:, None, :2]
        x = local[..., 0] * c[:, None] - local[..., 1] * s[:, None]
        y = local[..., 0] * s[:, None] + local[..., 1] * c[:, None]
        return np.stack([x, y], axis=-1) + self.centre_m[:, None, :2]

    def corners(self) -> np.ndarray:
        """(B, 8, 3) box corners in odom (m)."""
        fp = self.footprint_corners()
        z0 = (self.centre_m[:, 2] - self.half_extent_m[:, 2])[:, None, None]
        z1 = (self.centre_m[:, 2] + self.half_extent_m[:, 2])[:, None, None]
        low = np.concatenate([fp, np.broadcast_to(z0, fp.shape[:2] + (1,))], axis=-1)
        high = np.concatenate([fp, np.broadcast_to(z1, fp.shape[:2] + (1,))], axis=-1)
        return np.concatenate([low, high], axis=1)


def intersect_box(origin_m: np.ndarray, dirs: np.ndarray, centre_m: np.ndarray, yaw_rad: float,
                  half_extent_m: np.ndarray) -> np.ndarray:
    """Ray parameter ``t`` (...) where rays ``origin_m + t * dirs`` (dirs (..., 3)) enter one box
    (inf on a miss or when the origin is inside). Keeps the dtype of ``dirs``."""
    c, s = float(np.cos(yaw_rad)), float(np.sin(yaw_rad))
    rel = np.asarray(origin_m, dtype=np.float64) - np.asarray(centre_m, dtype=np.float64)
    o = (c * rel[0] + s * rel[1], -s * rel[0] + c * rel[1], float(rel[2]))
    dx = c * dirs[..., 0] + s * dirs[..., 1]
    dy = -s * dirs[..., 0] + c * dirs[..., 1]
    dz = dirs[..., 2]
    tn = None
    tf = None
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        for k, d in enumerate((dx, dy, dz)):
            h = float(half_extent_m[k])
            inv = 1.0 / d
            t1 = (-h - o[k]) * inv
            t2 = (h - o[k]) * inv
            lo = np.minimum(t1, t2)
            hi = np.maximum(t1, t2)
            if tn is None:
                tn, tf = lo, hi
            else:
                np.maximum(tn, lo, out=tn)
                np.minimum(tf, hi, out=tf)
        hit = (tf >= tn) & (tn > 1e-6)
    return np.where(hit, tn, np.inf)
