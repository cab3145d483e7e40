# Sourced by the project's scripts: loopback-only DDS discovery and the shipped Fast DDS profile.
export ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST
_cm_root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
if [ -z "${FASTRTPS_DEFAULT_PROFILES_FILE:-}" ] && [ -f "$_cm_root/config/fastdds_large_messages.xml" ]; then
  export FASTRTPS_DEFAULT_PROFILES_FILE="$_cm_root/config/fastdds_large_messages.xml"
fi
export PATH="$_cm_root/.venv/bin:$PATH"
export PYTHONUNBUFFERED=1
