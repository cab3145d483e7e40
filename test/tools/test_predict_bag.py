import json

import numpy as np
import pytest
from rosbags.highlevel import AnyReader

from crossmodal_ros.core.input_kinds import DEFAULT_TOPICS
from crossmodal_ros.core.muting import MuteWindow, parse_mute
from crossmodal_ros.tools.predict_bag import main


@pytest.mark.parametrize("spec, expected", [
    ("/a", MuteWindow("/a", 0.0, None)),
    ("/a@8-14", MuteWindow("/a", 8.0, 14.0)),
    ("/a@8-", MuteWindow("/a", 8.0, None)),
])
def test_parse_mute(spec, expected):
    assert parse_mute(spec) == expected


@pytest.mark.parametrize("spec", ["@1-2", "/a@5-3", "/a@x-2", "/a@3"])
def test_parse_mute_rejects(spec):
    with pytest.raises(ValueError):
        parse_mute(spec)


def test_predict_bag_summary_and_output_bag(tiny_bag, tmp_path):
    out = tmp_path / "pred"
    summary_path = tmp_path / "summary.json"
    rc = main([str(tiny_bag), "--out", str(out), "--mute", f"{DEFAULT_TOPICS['lidar']}@2-3.5",
               "--summary-json", str(summary_path), "--checkpoint", "constant_velocity"])
    assert rc == 0
    s = json.loads(summary_path.read_text())
    assert s["cycles"] == 60 and s["silent_cycles"] == 0
    assert [b for _, b in s["branch_timeline"]] == ["lidar", "rgb", "lidar"]
    assert s["failover_delay_s"] == pytest.approx(0.5)  # last cloud at 1.9 s, STALE after 0.45 s, next cycle 2.4 s
    # rgb cycles start after 2 s: no full 4 s future
    assert s["latency_ms"]["p50_ms"] > 0 and set(s["metrics"]["constant_velocity"]["N=1"]) == {"lidar"}
    cv = s["metrics"]["constant_velocity"]["N=1"]["lidar"]
    assert cv["count"] > 0 and set(cv["per_class"]) >= {"all", "car", "pedestrian"}
    for name in ("kalman_cv", "kalman_ctrv"):  # the baselines on the very same rows
        assert s["metrics"][name]["N=1"]["lidar"]["count"] == cv["count"]
        assert list(s["metrics"][name]["served"]["lidar"]) == [f"lidar: {name}"]
    assert s["metrics"]["constant_velocity"]["K=6"]["lidar"]["num_modes"] == 1
    with AnyReader([out]) as reader:
        topics = {c.topic: c.msgcount for c in reader.connections}
    assert topics["/crossmodal_predictor/markers"] == 60 and topics["/crossmodal_predictor/active_branch"] == 3


def test_predict_bag_is_deterministic(tiny_bag, tmp_path):
    outs = []
    for i in range(2):
        path = tmp_path / f"s{i}.json"
        assert main([str(tiny_bag), "--out", str(tmp_path / f"o{i}"), "--summary-json", str(path),
                     "--checkpoint", "constant_velocity"]) == 0
        s = json.loads(path.read_text())
        s.pop("latency_ms")
        s["problems"].pop("cycle_overrun", None)  # wall-clock budget: the one non-deterministic report
        outs.append(s)
    assert outs[0] == outs[1]


def test_a_recording_on_other_topics_is_read_with_remap(tiny_bag, tmp_path):
    from renamed_bags import write_renamed_bag

    from crossmodal_ros.offline.bag_run import find_ground_truth

    renamed = write_renamed_bag(tiny_bag, tmp_path / "renamed", {DEFAULT_TOPICS["lidar"]: "/my/points",
                                                                 DEFAULT_TOPICS["tracks"]: "/my/objects"})
    truth = str(find_ground_truth(tiny_bag))
    common = ["--checkpoint", "constant_velocity", "--ground-truth", truth, "--mute", f"{DEFAULT_TOPICS['lidar']}@2-3.5"]
    summaries = []
    for i, (bag, extra) in enumerate([(tiny_bag, []), (renamed, ["--remap", f"{DEFAULT_TOPICS['lidar']}:=/my/points",
                                                                 "--remap", f"{DEFAULT_TOPICS['tracks']}:=/my/objects"])]):
        path = tmp_path / f"s{i}.json"
        assert main([str(bag), "--out", str(tmp_path / f"o{i}"), "--summary-json", str(path), *common, *extra]) == 0
        s = json.loads(path.read_text())
        s.pop("latency_ms")
        s["problems"].pop("cycle_overrun", None)
        summaries.append(s)
    assert summaries[0] == summaries[1] and summaries[0]["cycles"] == 60  # --mute names the node's topic
    # without --remap the renamed recording has no tracks for the node: no cycle at all
    assert main([str(renamed), "--out", str(tmp_path / "o2"), "--summary-json", str(tmp_path / "s2.json"),
                 *common]) == 0
    assert json.loads((tmp_path / "s2.json").read_text())["cycles"] == 0


def test_a_remap_of_no_input_is_refused(tiny_bag, tmp_path, caplog):
    assert main([str(tiny_bag), "--out", str(tmp_path / "o"), "--checkpoint", "constant_velocity",
                 "--remap", "/sensing/lidar/point:=/my/points"]) == 2
    assert "/sensing/lidar/point: not an input of the node" in caplog.text


def test_with_the_rgb_branch_off_a_lidar_outage_goes_to_motion_only(tiny_bag, tmp_path):
    params = tmp_path / "params.yaml"
    params.write_text("/**:\n  ros__parameters:\n    branch:\n      rgb: false\n")
    summary_path = tmp_path / "summary.json"
    assert main([str(tiny_bag), "--out", str(tmp_path / "pred"), "--mute", f"{DEFAULT_TOPICS['lidar']}@2-3.5",
                 "--summary-json", str(summary_path), "--checkpoint", "constant_velocity",
                 "--params-file", str(params)]) == 0
    s = json.loads(summary_path.read_text())
    assert [b for _, b in s["branch_timeline"]] == ["lidar", "motion_only", "lidar"]
    assert s["silent_cycles"] == 0


def test_json_holds_per_agent_errors_that_crossmodal_compare_pairs_across_branches(tiny_bag, tmp_path):
    from crossmodal_ros.tools.compare import compare

    files = {}
    for name, mute in (("plain", []), ("muted", ["--mute", DEFAULT_TOPICS["lidar"]])):
        files[name] = tmp_path / f"{name}.json"
        assert main([str(tiny_bag), "--out", str(tmp_path / name), "--checkpoint", "constant_velocity",
                     *mute, "--json", str(files[name])]) == 0
        assert files[name].with_suffix(".npz").is_file()
    assert set(json.loads(files["plain"].read_text())["constant_velocity"]["N=1"]) == {"lidar"}
    assert "rgb" in json.loads(files["muted"].read_text())["constant_velocity"]["N=1"]
    # constant velocity predicts the same on either branch: the rgb rows are paired, no difference
    r = compare(str(files["muted"]), str(files["plain"]), "constant_velocity", "constant_velocity", "minFDE", "4s",
                "N=1", "N=1", view="rgb", resamples=999, view_b="lidar")
    assert r["paired_agents"] > 0 and r["unpaired"]["a"] == 0
    assert r["groups"]["all"]["difference"] == 0.0
    with np.load(files["plain"].with_suffix(".npz")) as rows:  # named by the recording folder, not "bag"
        assert set(rows["lidar/recording"]) == {tiny_bag.parent.name}
    # the model against a baseline within one replay
    r = compare(str(files["plain"]), str(files["plain"]), "constant_velocity", "kalman_cv", "minFDE", "4s",
                "N=1", "N=1", view="lidar", resamples=999)
    assert r["paired_agents"] > 0 and r["unpaired"] == {"a": 0, "b": 0}


def test_json_without_ground_truth_is_refused(tmp_path, caplog):
    from bagbuilders import write_tiny_bag

    bag = write_tiny_bag(tmp_path / "rec" / "bag")
    (bag.parent / "ground_truth.npz").unlink(missing_ok=True)
    (bag / "ground_truth.npz").unlink(missing_ok=True)
    assert main([str(bag), "--out", str(tmp_path / "o"), "--checkpoint", "constant_velocity",
                 "--json", str(tmp_path / "e.json")]) == 2
    assert "--json needs ground truth" in caplog.text
