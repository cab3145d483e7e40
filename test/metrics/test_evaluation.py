"""The evaluation loop: every method on the same agents, per class, K-mode cells and per-agent rows."""

import numpy as np
import torch

from crossmodal_ros.core.predictor import BASELINE_PREDICTORS, baseline_forecasts
from crossmodal_ros.core.types import CLASS_ID
from crossmodal_ros.metrics.evaluation import (
    evaluate,
    kinematic_method,
    results_from_errors,
    success_curves,
)
from crossmodal_ros.metrics.tables import results_to_markdown

DT = 0.4


def batch():
    """One window, three agents: a car at 5 m/s along x, a pedestrian at 1 m/s along y (both exact
    straight lines) and a car with an incomplete future (not evaluated)."""
    t_past = (np.arange(5) - 4) * DT
    t_fut = (np.arange(10) + 1) * DT
    past = np.zeros((1, 3, 5, 2), np.float32)
    fut = np.zeros((1, 3, 10, 2), np.float32)
    past[0, 0, :, 0], fut[0, 0, :, 0] = 5 * t_past, 5 * t_fut
    past[0, 1, :, 1], fut[0, 1, :, 1] = 1 * t_past, 1 * t_fut + 0.5  # the pedestrian steps 0.5 m aside
    fv = np.ones((1, 3, 10), bool)
    fv[0, 2, 5:] = False
    return {"bev_past_m": torch.from_numpy(past), "bev_future_m": torch.from_numpy(fut),
            "past_valid": torch.ones(1, 3, 5, dtype=torch.bool), "future_valid": torch.from_numpy(fv),
            "class_ids": torch.tensor([[CLASS_ID["car"], CLASS_ID["pedestrian"], CLASS_ID["car"]]]),
            "track_ids": torch.tensor([[11, 12, 13]]), "stamp_ns": torch.tensor([1000]),
            "sample_index": torch.tensor([0])}


def run():
    fns = baseline_forecasts()
    baselines = {name: kinematic_method(fn, DT) for name, fn in fns.items()}
    return evaluate(None, [batch()], ("bev",), (1, 20), DT, "none", baselines=baselines,
                    recording_of=lambda i: f"rec{i}")


def test_every_baseline_scores_the_same_agents_per_class():
    results = results_from_errors(run())
    assert set(results) == set(BASELINE_PREDICTORS)
    for name in results:
        cell = results[name]["N=1"]["bev"]
        assert cell["count"] == 2
        assert cell["per_class"]["car"]["minFDE"]["4s"] < 1e-5
        np.testing.assert_allclose(cell["per_class"]["pedestrian"]["minFDE"]["4s"], 0.5, atol=1e-5)
        assert cell["per_class"]["bus"]["count"] == 0 and cell["per_class"]["all"]["count"] == 2
        np.testing.assert_allclose(cell["minFDE"]["4s"], 0.25, atol=1e-5)


def test_k_block_of_a_single_trajectory_baseline_has_one_mode_with_probability_one():
    k = results_from_errors(run())["kalman_cv"]["K=6"]["bev"]
    assert k["num_modes"] == 1
    np.testing.assert_allclose(k["brier_minFDE"]["4s"], k["minFDE"]["4s"], atol=1e-9)
    assert k["MR"]["4s"] == 0.0


def test_smoothness_is_reported_beside_the_true_futures():
    sm = results_from_errors(run())["constant_velocity"]["N=1"]["bev"]["smoothness"]
    np.testing.assert_allclose(sm["second_difference_m_per_step2"], 0.0, atol=1e-5)
    assert sm["ground_truth"]["heading_change_rad_per_step"] is not None


def test_per_agent_rows_carry_recording_stamp_track_and_class():
    arrays = run().to_npz_arrays()
    assert arrays["bev/recording"].tolist() == ["rec0", "rec0"]
    assert arrays["bev/track_id"].tolist() == [11, 12]
    assert arrays["bev/stamp_ns"].tolist() == [1000, 1000]
    assert arrays["bev/kalman_ctrv/N=1/minFDE"].shape == (2, 4)


def test_markdown_has_the_per_class_table_first_and_curves_exist():
    records = run()
    md = results_to_markdown(results_from_errors(records))
    assert md.index("per class") < md.index("ADE / FDE in m")
    assert "| pedestrian | kalman_cv |" in md
    assert set(success_curves(records, "bev", 5.0, "pedestrian")) == set(BASELINE_PREDICTORS)


def test_npz_round_trip_and_adding_a_method_to_an_earlier_evaluation():
    from crossmodal_ros.metrics.evaluation import (
        EvaluationRecords,
        constant_velocity_method,
    )

    only_cv = evaluate(None, [batch()], ("bev",), (1,), DT, "none", baselines={"constant_velocity": constant_velocity_method(DT)},
                       recording_of=lambda i: f"rec{i}")
    back = EvaluationRecords.from_npz_arrays(only_cv.to_npz_arrays())
    fns = baseline_forecasts()
    more = evaluate(None, [batch()], ("bev",), (1,), DT, "none", baselines={"kalman_cv": kinematic_method(fns["kalman_cv"], DT)},
                    recording_of=lambda i: f"rec{i}")
    results = results_from_errors(back.merge(more))
    assert set(results) == {"constant_velocity", "kalman_cv"}
    np.testing.assert_allclose(results["constant_velocity"]["N=1"]["bev"]["minFDE"]["4s"], 0.25, atol=1e-5)


def _tiny_scorer_model(**over):
    """A small untrained full model with a mode scorer and one synthetic window for it."""
    from crossmodal_ros.core.model_inputs import InputsConfig
    from crossmodal_ros.networks.config import ModelConfig
    from crossmodal_ros.networks.registry import build_model
    from crossmodal_ros.training.synthetic_batch import synthetic_batch

    torch.manual_seed(0)
    inputs = InputsConfig()
    tiny = dict(cnn_channels=(4, 4, 8, 16), node_dim=16, gnn_dim=16, cond_dim=16, latent_dim=4,
                encoder_hidden=(16,), decoder_hidden=(16,))
    model = build_model(ModelConfig(variant="full", mode_scorer=True, **tiny, **over), inputs).eval()
    b = synthetic_batch(inputs, batch_size=1, num_agents=3)
    return model, b


def test_latent_scale_zero_scores_every_sample_as_the_z0_prediction():
    model, b = _tiny_scorer_model()
    table = evaluate(model, [b], ("bev",), (1, 5), DT, "m", with_constant_velocity=False,
                     latent_scale=0.0).tables["bev"]
    assert len(table.column(("m", "N=1", "minFDE"))) > 0
    np.testing.assert_allclose(table.column(("m", "N=5", "minFDE")), table.column(("m", "N=1", "minFDE")), atol=1e-5)
    np.testing.assert_allclose(table.column(("m", "top", "minFDE")), table.column(("m", "N=1", "minFDE")), atol=1e-5)


def test_a_mode_scorer_model_with_one_sample_is_scored_on_its_z0_mode():
    """N = 1 draws too few samples for the scorer: the K block is the z = 0 path with probability 1."""
    model, b = _tiny_scorer_model()
    table = evaluate(model, [b], ("bev",), (1,), DT, "m", with_constant_velocity=False).tables["bev"]
    np.testing.assert_allclose(table.column(("m", "top", "minFDE")), table.column(("m", "N=1", "minFDE")), atol=1e-5)


def test_with_one_sample_the_handoff_still_sets_the_top_mode_as_the_node_does():
    """N = 1 and a handoff for every agent: the top mode is the handoff's path (as
    ``LearnedPredictor`` publishes it); the N = 1 block stays the raw z = 0 sample."""
    from crossmodal_ros.core.handoff import Handoff
    from crossmodal_ros.core.types import AGENT_CLASSES
    from crossmodal_ros.metrics.evaluation import eval_mask

    model, b = _tiny_scorer_model(prior="kalman_cv")
    plain = evaluate(model, [b], ("bev",), (1,), DT, "m", with_constant_velocity=False).tables["bev"]
    model.handoff = Handoff.from_classes({c: float("inf") for c in AGENT_CLASSES})
    table = evaluate(model, [b], ("bev",), (1,), DT, "m", with_constant_velocity=False).tables["bev"]
    np.testing.assert_allclose(table.column(("m", "N=1", "minFDE")), plain.column(("m", "N=1", "minFDE")), atol=1e-6)
    _, modes, probs = model.predict_modes(b, "bev", 1, 6)
    handed, take = model.apply_handoff(b, "bev", modes)
    mask = eval_mask(b, "bev", model.inputs_cfg).numpy()
    assert probs is None and take[mask].all()
    want = np.linalg.norm(handed[mask][:, 0, -1] - b["bev_future_m"].numpy()[mask][:, -1], axis=-1)
    np.testing.assert_allclose(table.column(("m", "top", "minFDE"))[:, -1], want, atol=1e-4)
    assert not np.allclose(want, plain.column(("m", "top", "minFDE"))[:, -1], atol=1e-3)
