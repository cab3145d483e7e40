"""Preview images of a scenario: bird's-eye map (lanes, walkways, static boxes, agents, LiDAR
points) and one camera frame beside its label image."""

from __future__ import annotations

import logging
from pathlib import Path

import numpy as np

from crossmodal_ros.core.geometry import transform_points

LOG = logging.getLogger(__name__)

#: Cityscapes palette (train id -> RGB) for label previews.
CITYSCAPES_PALETTE = np.zeros((256, 3), np.uint8)
CITYSCAPES_PALETTE[:19] = [
    (128, 64, 128), (244, 35, 232), (70, 70, 70), (102, 102, 156), (190, 153, 153), (153, 153, 153),
    (250, 170, 30), (220, 220, 0), (107, 142, 35), (152, 251, 152), (70, 130, 180), (220, 20, 60),
    (255, 0, 0), (0, 0, 142), (0, 0, 70), (0, 60, 100), (0, 80, 100), (0, 0, 230), (119, 11, 32)]


def write_previews(scenario, out_dir: Path, frames_ahead: int = 30) -> list[Path]:
    """Step ``scenario`` ``frames_ahead`` frames, then write ``preview_bev.png`` and
    ``preview_camera.png`` into ``out_dir``. Returns the paths."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.patches import Polygon

    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    for _ in range(frames_ahead):
        scenario.advance()
    obs = scenario.sense()
    world = scenario.world
    ex, ey, eyaw, _, _ = obs["ego"]
    fig, ax = plt.subplots(figsize=(9, 9))
    r = world.raster
    H, W = r.label.shape
    ax.imshow(r.colour, origin="lower", extent=(r.origin_m[0], r.origin_m[0] + W * r.res_m, r.origin_m[1], r.origin_m[1] + H * r.res_m))
    for lane in world.lanes:
        ax.plot(lane.path.xy_m[:, 0], lane.path.xy_m[:, 1], lw=0.5, color="cyan" if lane.kind == "lane" else "orange", alpha=0.6)
    for e in world.walk_edges:
        ax.plot(e.path.xy_m[:, 0], e.path.xy_m[:, 1], lw=0.5, color="magenta", alpha=0.6)
    sb = world.static_boxes
    for fp in sb.footprint_corners():
        ax.add_patch(Polygon(fp, closed=True, fc="none", ec="k", lw=0.5))
    boxes = obs["boxes"]
    agent = boxes.source_id >= 0
    for fp in boxes.footprint_corners()[agent]:
        ax.add_patch(Polygon(fp, closed=True, fc="red", ec="k", lw=0.5, alpha=0.8))
    pts, _, _ = obs["lidar"]
    T_ol = scenario.T_odom_from_base() @ scenario.rig.T_ego_from_lidar
    pw = transform_points(T_ol, pts.astype(np.float64))
    ax.scatter(pw[::3, 0], pw[::3, 1], s=0.2, c=pw[::3, 2], cmap="viridis")
    ax.plot([ex], [ey], "b*", ms=12)
    ax.set_xlim(ex - 60, ex + 60)
    ax.set_ylim(ey - 60, ey + 60)
    ax.set_aspect("equal")
    ax.set_title(f"seed {scenario.seed} layout {scenario.layout} t={scenario.frame * 0.1:.1f}s")
    bev = out_dir / "preview_bev.png"
    fig.savefig(bev, dpi=110)
    plt.close(fig)
    paths = [bev]
    if "camera" in obs:
        import cv2
        rgb, label, _ = obs["camera"]
        img = np.concatenate([rgb, CITYSCAPES_PALETTE[label]], axis=0)
        cam = out_dir / "preview_camera.png"
        cv2.imwrite(str(cam), cv2.cvtColor(img, cv2.COLOR_RGB2BGR))
        paths.append(cam)
    LOG.info("previews written: %s", paths)
    return paths
