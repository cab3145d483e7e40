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
