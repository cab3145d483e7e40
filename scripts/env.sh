# Sourced by the project's scripts: loopback-only DDS discovery and the venv on PATH.
# No Fast DDS profile is exported: the node starts its own participant with
# config/fastdds_large_messages.xml (unless FASTRTPS_DEFAULT_PROFILES_FILE is set), and the
# publishers (crossmodal-replay, tests) use default DDS settings, as a real driver would.
export ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST
_cm_root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
export PATH="$_cm_root/.venv/bin:$PATH"
export PYTHONUNBUFFERED=1
