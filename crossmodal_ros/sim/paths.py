"""Arc-length parametrised 2D polylines (metres, odom frame) used for lanes and walkways."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class Path:
    """A polyline resampled at a fixed spacing.

    ``xy_m`` (N, 2) points, ``s_m`` (N,) arc length from the start, ``heading_rad`` (N,)
    unwrapped tangent direction, ``curvature_1pm`` (N,) signed curvature (1/m, + = left turn).
    """

    xy_m: np.ndarray
    s_m: np.ndarray
    heading_rad: np.ndarray
    curvature_1pm: np.ndarray

    @property
    def length_m(self) -> float:
        return float(self.s_m[-1])

    @staticmethod
    def from_points(points_xy_m, spacing_m: float = 0.5) -> "Path":
        """Resample a polyline (at least two distinct points) at ``spacing_m``."""
        pts = np.asarray(points_xy_m, dtype=np.float64)
        seg = np.linalg.norm(np.diff(pts, axis=0), axis=1)
        keep = np.concatenate([[True], seg > 1e-9])
        pts = pts[keep]
        seg = np.linalg.norm(np.diff(pts, axis=0), axis=1)
        s_in = np.concatenate([[0.0], np.cumsum(seg)])
        total = float(s_in[-1])
        n = max(2, int(np.ceil(total / spacing_m)) + 1)
        s = np.linspace(0.0, total, n)
        xy = np.stack([np.interp(s, s_in, pts[:, 0]), np.interp(s, s_in, pts[:, 1])], axis=1)
        d = np.gradient(xy, axis=0)
        heading = np.unwrap(np.arctan2(d[:, 1], d[:, 0]))
        ds = max(total / (n - 1), 1e-6)
        curvature = np.gradient(heading) / ds
        if n >= 5:
            kernel = np.ones(5) / 5.0
            curvature = np.convolve(np.pad(curvature, 2, mode="edge"), kernel, mode="valid")
        return Path(xy_m=xy, s_m=s, heading_rad=heading, curvature_1pm=curvature)

    def at(self, s_m):
        """Position (M, 2) and heading (M,) at arc lengths ``s_m`` (clipped to the path)."""
        s = np.clip(np.atleast_1d(np.asarray(s_m, dtype=np.float64)), 0.0, self.length_m)
        x = np.interp(s, self.s_m, self.xy_m[:, 0])
        y = np.interp(s, self.s_m, self.xy_m[:, 1])
        h = np.interp(s, self.s_m, self.heading_rad)
        return np.stack([x, y], axis=1), h

    def curvature_at(self, s_m) -> np.ndarray:
        s = np.clip(np.atleast_1d(np.asarray(s_m, dtype=np.float64)), 0.0, self.length_m)
        return np.interp(s, self.s_m, self.curvature_1pm)

    def offset(self, lateral_m: float) -> np.ndarray:
        """Points shifted ``lateral_m`` to the left (negative: right) of the path."""
        normal = np.stack([-np.sin(self.heading_rad), np.cos(self.heading_rad)], axis=1)
        return self.xy_m + lateral_m * normal

    def reversed(self) -> "Path":
        return Path.from_points(self.xy_m[::-1], spacing_m=max(self.length_m / (len(self.s_m) - 1), 1e-3))

    def project(self, xy_m: np.ndarray) -> tuple[float, float]:
        """Arc length and signed lateral offset (m, + left) of the nearest path point to ``xy_m``."""
        d = np.linalg.norm(self.xy_m - np.asarray(xy_m)[None, :], axis=1)
        i = int(np.argmin(d))
        h = self.heading_rad[i]
        rel = np.asarray(xy_m) - self.xy_m[i]
        return float(self.s_m[i]), float(-np.sin(h) * rel[0] + np.cos(h) * rel[1])


def concatenate(paths: list[Path], spacing_m: float = 0.5) -> Path:
    """One path through consecutive paths whose ends meet."""
    pts = [paths[0].xy_m]
    for p in paths[1:]:
        pts.append(p.xy_m[1:])
    return Path.from_points(np.concatenate(pts, axis=0), spacing_m=spacing_m)


def bezier(p0, h0_rad: float, p1, h1_rad: float, spacing_m: float = 0.5) -> Path:
    """Cubic Bezier from ``p0`` heading ``h0_rad`` to ``p1`` heading ``h1_rad`` (lane connector)."""
    p0 = np.asarray(p0, dtype=np.float64)
    p1 = np.asarray(p1, dtype=np.float64)
    chord = float(np.linalg.norm(p1 - p0))
    k = 0.39 * chord if abs(np.sin(h1_rad - h0_rad)) > 0.3 else chord / 3.0
    c0 = p0 + k * np.array([np.cos(h0_rad), np.sin(h0_rad)])
    c1 = p1 - k * np.array([np.cos(h1_rad), np.sin(h1_rad)])
    t = np.linspace(0.0, 1.0, max(8, int(chord / 0.25)))[:, None]
    pts = (1 - t) ** 3 * p0 + 3 * (1 - t) ** 2 * t * c0 + 3 * (1 - t) * t ** 2 * c1 + t ** 3 * p1
    return Path.from_points(pts, spacing_m=spacing_m)
