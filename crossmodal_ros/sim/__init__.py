"""Synthetic driving world that writes rosbag2 recordings (see ``sim.recording`` for the layout)."""

from crossmodal_ros.sim.recording import RecordingPaths, Scenario, generate_recording
from crossmodal_ros.data.sensor_rig import SensorRig

__all__ = ["RecordingPaths", "Scenario", "SensorRig", "generate_recording"]
