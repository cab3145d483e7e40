"""av2-score says which branch/backend served each row and warns loudly when the model never ran."""

import json

from crossmodal_ros.tools.import_data import main


def test_rows_name_their_backend_and_a_model_that_served_no_cycle_is_flagged(tiny_bag, tmp_path, caplog):
    out = tmp_path / "score.json"
    # a "model" every cycle of which is served by a kinematic backend (as a model on a log without
    # LiDAR sweeps, where every cycle runs motion_only on constant velocity)
    assert main(["av2-score", str(tiny_bag.parent), "--checkpoint", "kalman_cv", "--json", str(out)]) == 0
    res = json.loads(out.read_text())
    assert res["_meta"]["model_cycles"] == 0 and "never ran" in res["_meta"]["warning"]
    assert any("WARNING" in r.message and "never ran" in r.message for r in caplog.records)
    assert out.with_suffix(".md").read_text().startswith("**WARNING")
    assert res["model"]["served"]["bev"] and all(k.endswith(": kalman_cv") for k in res["model"]["served"]["bev"])
    for name in ("constant_velocity", "kalman_ctrv"):  # the baselines on the very same rows
        assert res[name]["N=1"]["bev"]["count"] == res["model"]["N=1"]["bev"]["count"] > 0
    assert out.with_suffix(".npz").is_file()


def test_no_warning_when_scoring_constant_velocity_alone(tiny_bag, tmp_path):
    out = tmp_path / "cv.json"
    assert main(["av2-score", str(tiny_bag.parent), "--json", str(out)]) == 0
    res = json.loads(out.read_text())
    assert res["_meta"]["warning"] is None and "constant_velocity" in res and "model" not in res


def test_paths_hold_the_scored_rows_truth_and_each_methods_top_mode(tiny_bag, tmp_path):
    import numpy as np

    out, paths = tmp_path / "p.json", tmp_path / "paths.npz"
    assert main(["av2-score", str(tiny_bag.parent), "--checkpoint", "kalman_cv", "--json", str(out),
                 "--paths", str(paths)]) == 0
    res = json.loads(out.read_text())
    with np.load(paths) as p:
        n = res["model"]["N=1"]["bev"]["count"]
        assert p["truth"].shape == (n, 10, 2) and p["model"].shape == p["constant_velocity"].shape == (n, 10, 2)
        assert len(p["stamp_ns"]) == len(p["track_id"]) == len(p["class_id"]) == n
        assert "model/sample0" not in p.files  # a kinematic "model" publishes no samples
        fde = np.linalg.norm(p["constant_velocity"][:, -1] - p["truth"][:, -1], axis=1).mean()
    assert abs(fde - res["constant_velocity"]["N=1"]["bev"]["minFDE"]["4s"]) < 1e-9  # the same rows
