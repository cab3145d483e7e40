"""crossmodal-ablations: plans are checked, commands are built from them, and the report averages
seeds per agent before the recording-level comparison (hand-made errors, exact values)."""

import json

import numpy as np
import pytest
import yaml

from crossmodal_ros.core.config_loading import ConfigError
from crossmodal_ros.tools import ablations
from crossmodal_ros.tools.ablations import AblationPlan, load_plan, report, run_dir, train_command


def plan_for(tmp_path, **over) -> AblationPlan:
    base = dict(base_config="config/train/ablation_base.yaml", out_dir=str(tmp_path / "out"), steps=5, seeds=(0, 1),
                arms={"emb": [], "cvae": ["model.variant=no_reg"]}, comparisons=(("cvae", "emb"),), baselines=())
    base.update(over)
    return AblationPlan(**base)


def write_scored_run(plan, arm, seed, fde_n1, fde_n20, recording, track):
    """A run's test.json + .npz as crossmodal-eval writes them (only the columns the report reads)."""
    run = run_dir(plan, arm, seed)
    run.mkdir(parents=True)
    name = ablations.method_name(arm, seed)
    arrays = {"bev/recording": np.asarray(recording).astype(str), "bev/stamp_ns": np.zeros(len(track), np.int64),
              "bev/track_id": np.asarray(track), "bev/class_id": np.zeros(len(track), np.int64)}
    for block, fde in (("N=1", fde_n1), ("N=20", fde_n20)):
        values = np.repeat(np.asarray(fde, float)[:, None], 4, axis=1)
        arrays[f"bev/{name}/{block}/minFDE"] = values
        arrays[f"bev/{name}/{block}/minADE"] = values / 2
    np.savez(run / "test.npz", **arrays)
    (run / "test.json").write_text(json.dumps({name: {}}))


def test_the_shipped_plan_loads_and_names_every_compared_arm():
    plan = load_plan("config/ablations/table1.yaml")
    assert len(plan.seeds) >= 3 and "emb" in plan.arms
    assert {a for pair in plan.comparisons for a in pair} <= set(plan.arms)


def test_an_unknown_plan_key_is_refused(tmp_path):
    path = tmp_path / "plan.yaml"
    path.write_text(yaml.safe_dump({"base_config": "x.yaml", "arms": {"a": []}, "sedes": [0]}))
    with pytest.raises(ConfigError, match="sedes"):
        load_plan(path)


def test_a_comparison_must_name_two_arms_of_the_plan(tmp_path):
    with pytest.raises(ValueError, match="needs two arm names"):
        plan_for(tmp_path, comparisons=(("cvae", "nope"),))


def test_the_train_command_puts_the_arm_after_the_common_overrides_and_fixes_seed_steps_and_folder(tmp_path):
    plan = plan_for(tmp_path, common_overrides=("train.torch_threads=1",))
    cmd = train_command(plan, "cvae", 1)
    tail = cmd[cmd.index("--config") + 2:]
    assert tail == ["train.torch_threads=1", "model.variant=no_reg", "train.seed=1", "train.max_steps=5",
                    "train.max_minutes=0", f"train.out_dir={tmp_path / 'out' / 'cvae' / 's1'}"]


def test_the_report_averages_seeds_per_agent_then_compares_over_recordings(tmp_path):
    plan = plan_for(tmp_path)
    rec, track = ["r0", "r0", "r1", "r1"], [1, 2, 1, 2]
    write_scored_run(plan, "emb", 0, [1.0, 2.0, 3.0, 4.0], [0.5, 0.5, 0.5, 0.5], rec, track)
    write_scored_run(plan, "emb", 1, [3.0, 2.0, 1.0, 4.0], [0.5, 0.5, 0.5, 0.5], rec, track)
    # cvae's seed 1 lists its agents in another order: rows pair by (recording, stamp, track)
    write_scored_run(plan, "cvae", 0, [2.0, 3.0, 4.0, 5.0], [1.0, 1.0, 1.0, 1.0], rec, track)
    write_scored_run(plan, "cvae", 1, [6.0, 5.0, 4.0, 3.0], [1.0, 1.0, 1.0, 1.0], rec[::-1], track[::-1])
    result = report(plan, resamples=999)
    emb = result["arms"]["emb"]["metrics"]["N=1/minFDE"]
    assert emb["mean"] == pytest.approx(2.5) and emb["per_seed"] == {"0": 2.5, "1": 2.5}
    # cvae seed 1 in emb's order: [3, 4, 5, 6]; seed-averaged cvae [2.5, 3.5, 4.5, 5.5], emb [2, 2, 2, 4]
    diff = result["comparisons"][0]["metrics"]["N=1/minFDE"]
    assert diff["difference"] == pytest.approx(np.mean([0.5, 1.5, 2.5, 1.5]))
    assert diff["per_seed_difference"] == {"0": pytest.approx(1.0), "1": pytest.approx(2.0)}
    assert diff["recordings"] == 2 and diff["agents"] == 4
    assert result["comparisons"][0]["metrics"]["N=20/minFDE"]["difference"] == pytest.approx(0.5)
    assert (tmp_path / "out" / "ablations.png").is_file()
    md = (tmp_path / "out" / "ablations.md").read_text()
    assert "| cvae | emb | N=1/minFDE | 1.500 |" in md


def test_an_arm_without_scored_seeds_is_reported_empty_not_invented(tmp_path):
    plan = plan_for(tmp_path)
    write_scored_run(plan, "emb", 0, [1.0, 2.0], [0.5, 0.5], ["r0", "r1"], [1, 1])
    result = report(plan, resamples=99)
    assert result["arms"]["cvae"]["metrics"] == {} and result["comparisons"][0]["metrics"] == {}
    assert result["arms"]["emb"]["seeds"] == [0]


def test_a_difference_is_out_of_the_noise_only_if_the_interval_and_every_seed_agree():
    from crossmodal_ros.tools.ablations import out_of_noise

    agree = {"ci_low": 0.1, "ci_high": 0.3, "per_seed_difference": {"0": 0.2, "1": 0.05}}
    one_seed_flips = {"ci_low": 0.1, "ci_high": 0.3, "per_seed_difference": {"0": 0.2, "1": -0.05}}
    interval_spans_zero = {"ci_low": -0.1, "ci_high": 0.3, "per_seed_difference": {"0": 0.2, "1": 0.1}}
    assert out_of_noise(agree) and not out_of_noise(one_seed_flips) and not out_of_noise(interval_spans_zero)
    assert out_of_noise({"ci_low": -0.3, "ci_high": -0.1, "per_seed_difference": {"0": -0.2}})
