"""Agent classes of the synthetic world: size ranges and dynamic limits, semantic labels and
body colours."""

from __future__ import annotations

from dataclasses import dataclass

from crossmodal_ros.core.types import CITYSCAPES_TRAIN_IDS


@dataclass(frozen=True)
class ClassSpec:
    """Size ranges (m) and dynamic limits of one agent class."""

    length_m: tuple[float, float]
    width_m: tuple[float, float]
    height_m: tuple[float, float]
    speed_factor: tuple[float, float]  # of the lane limit (vehicles) or absolute m/s (peds, cyclists)
    max_accel_mps2: float
    comfort_decel_mps2: float
    max_decel_mps2: float
    max_lateral_accel_mps2: float
    max_speed_mps: float



CLASS_SPECS: dict[str, ClassSpec] = {
    "car": ClassSpec((4.0, 4.9), (1.7, 1.95), (1.4, 1.7), (0.85, 1.05), 2.2, 2.5, 7.0, 2.2, 16.0),
    "truck": ClassSpec((6.5, 9.0), (2.3, 2.5), (2.8, 3.5), (0.75, 0.9), 1.3, 2.0, 5.5, 1.6, 14.0),
    "bus": ClassSpec((10.0, 12.0), (2.5, 2.55), (3.0, 3.2), (0.7, 0.85), 1.1, 1.8, 5.0, 1.4, 13.0),
    "cyclist": ClassSpec((1.7, 1.9), (0.6, 0.7), (1.7, 1.8), (4.0, 6.5), 1.2, 2.0, 4.0, 2.0, 7.0),
    "pedestrian": ClassSpec((0.5, 0.7), (0.5, 0.7), (1.6, 1.9), (1.0, 1.6), 1.0, 2.5, 3.0, 4.0, 1.7),
}
CLASS_LABEL = {"car": CITYSCAPES_TRAIN_IDS["car"], "truck": CITYSCAPES_TRAIN_IDS["truck"],
               "bus": CITYSCAPES_TRAIN_IDS["bus"], "cyclist": CITYSCAPES_TRAIN_IDS["rider"],
               "pedestrian": CITYSCAPES_TRAIN_IDS["person"]}


def agent_colour(agent_id: int, cls: str) -> tuple[float, float, float]:
    """Deterministic body colour per agent (RGB 0..255)."""
    h = (agent_id * 2654435761) % 2**32
    r, g, b = (h & 255), (h >> 8) & 255, (h >> 16) & 255
    if cls == "pedestrian":
        return (60 + r % 150, 40 + g % 120, 40 + b % 150)
    if cls == "cyclist":
        return (200, 60 + g % 100, 40)
    if cls == "bus":
        return (200, 170, 40)
    if cls == "truck":
        return (180 + r % 60, 180 + g % 60, 185)
    return (30 + r % 200, 30 + g % 200, 30 + b % 200)

