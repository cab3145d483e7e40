"""Start-up and configuration errors: one clear line and a non-zero exit, never a traceback.

All cases start the real node (``python -m crossmodal_ros.ros.node``) at once, in parallel.
"""

import os
import subprocess
import sys

import pytest

pytestmark = pytest.mark.dds


def cases(tmp_path):
    corrupt = tmp_path / "corrupt.pt"
    corrupt.write_bytes(b"\x80\x02 this is not a checkpoint" * 10)
    incompatible = tmp_path / "incompatible.pt"
    import torch

    torch.save({"format": "something else", "weights": {"w": torch.zeros(2)}}, incompatible)
    wrong_type = tmp_path / "wrong_type.yaml"
    wrong_type.write_text("/**:\n  ros__parameters:\n    health:\n      min_points: lots\n")
    old_topics = tmp_path / "old_topics.yaml"
    old_topics.write_text("/**:\n  ros__parameters:\n    topics:\n      lidar_points: /my/points\n")
    bad_yaml = tmp_path / "bad.yaml"
    bad_yaml.write_text("/**:\n  ros__parameters:\n    health: [unclosed\n")
    return {
        # (extra ros args, expected exit code, text the one line must contain)
        "missing checkpoint": (["-p", f"model.checkpoint:={tmp_path / 'nope.pt'}"], 2, "does not exist"),
        "corrupt checkpoint": (["-p", f"model.checkpoint:={corrupt}"], 2, "cannot load model.checkpoint"),
        "incompatible checkpoint": (["-p", f"model.checkpoint:={incompatible}"], 2, "cannot load model.checkpoint"),
        "negative timeout": (["-p", "health.lidar_timeout_s:=-2.0"], 2,
                             "parameter 'health.lidar_timeout_s' = -2.0: must be a positive number"),
        "fraction out of range": (["-p", "health.max_nonfinite_fraction:=1.5"], 2,
                                  "parameter 'health.max_nonfinite_fraction' = 1.5: must be in [0, 1]"),
        "unknown trigger": (["-p", "cycle.trigger:=sometimes"], 2,
                            "parameter 'cycle.trigger' = 'sometimes': must be 'tracks' or 'timer'"),
        "parameter of the wrong type": (["--params-file", str(wrong_type)], 2, "min_points"),
        "unknown tracks type": (["-p", "inputs.tracked_objects_type:=my_msgs/msg/Blobs"], 2,
                                "'inputs.tracked_objects_type'"),
        "tracks type not installed": (["-p", "inputs.tracked_objects_type:=autoware_perception_msgs/msg/TrackedObjects"],
                                      2, "autoware_perception_msgs"),
        "old topics section": (["--params-file", str(old_topics)], 2,
                               "parameter 'topics.lidar_points': topics are renamed by remapping"),
        "unparsable params file": (["--params-file", str(bad_yaml)], 2,
                                   f"cannot start ROS: RCLError: failed to initialize rcl: Couldn't parse params file: "
                                   f"'--params-file {bad_yaml}'. Error: Error parsing"),
        "missing params file": (["--params-file", str(tmp_path / "missing.yaml")], 2,
                                f"cannot start ROS: RCLError: failed to initialize rcl: Couldn't parse params file: "
                                f"'--params-file {tmp_path / 'missing.yaml'}'. Error: Error opening YAML file"),
    }


#: The default suite starts these few (parallel node start-ups are costly on 2 shared cores);
#: ``-m slow`` runs every case.
QUICK = ("corrupt checkpoint", "tracks type not installed", "missing params file", "old topics section")


def test_start_up_errors_are_one_line(tmp_path, domain_id):
    check_cases(tmp_path, domain_id, QUICK)


@pytest.mark.slow
def test_every_start_up_error_is_one_line(tmp_path, domain_id):
    check_cases(tmp_path, domain_id, tuple(cases(tmp_path)))


def check_cases(tmp_path, domain_id, names):
    env = dict(os.environ, ROS_DOMAIN_ID=str(domain_id), ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST")
    procs = {}
    table = {n: c for n, c in cases(tmp_path).items() if n in names}
    for name, (args, _, _) in table.items():
        cmd = [sys.executable, "-m", "crossmodal_ros.ros.node", "--ros-args", "--params-file",
               "config/crossmodal_predictor.yaml", *args]
        procs[name] = subprocess.Popen(cmd, env=env, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    failures = []
    for name, (args, code, text) in table.items():
        try:
            out, _ = procs[name].communicate(timeout=90)
        except subprocess.TimeoutExpired:
            procs[name].kill()
            out, _ = procs[name].communicate()
            out = "(still running after 90 s: it started instead of failing)\n" + out
        lines = [ln for ln in out.splitlines() if ln.strip()]
        errors = [ln for ln in lines if "[crossmodal_predictor]: error:" in ln]  # rcl may add its own line first
        ok = (procs[name].returncode == code and "Traceback" not in out and len(errors) == 1
              and text in errors[0])
        if not ok:
            failures.append(f"{name}: rc={procs[name].returncode}\n{out}")
    assert not failures, "\n\n".join(failures)
