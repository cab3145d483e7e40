"""Synthetic driving world that writes rosbag2 recordings (see ``sim.recorder`` for the layout)."""

from crossmodal_ros.sim.recorder import RecordingPaths, Scenario, generate_recording
from crossmodal_ros.sim.sensors_config import SensorRig

__all__ = ["RecordingPaths", "Scenario", "SensorRig", "generate_recording"]
