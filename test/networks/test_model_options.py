"""The session-3 model options on hand-made cases: the least-squares prior, agent-centric frames,
the polynomial decoder basis and the mode-probability head."""

import math
import threading

import numpy as np
import pytest
import torch

from crossmodal_ros.core.handoff import Handoff
from crossmodal_ros.core.helper_thread import set_helper_thread
from crossmodal_ros.core.kalman_cv import ADAPTIVE_MEAS_FLOOR_M, kalman_cv_forecast
from crossmodal_ros.core.kalman_noise import load_kalman_noise
from crossmodal_ros.core.model_inputs import InputsConfig
from crossmodal_ros.networks.config import ModelConfig
from crossmodal_ros.networks.cvae import polynomial_basis
from crossmodal_ros.networks.model import least_squares_line
from crossmodal_ros.networks.registry import build_model
from crossmodal_ros.training.losses import final_step_errors, mode_score_loss
from crossmodal_ros.training.synthetic_batch import synthetic_batch

INPUTS = InputsConfig()
TINY = dict(cnn_channels=(4, 4, 8, 16), node_dim=16, gnn_dim=16, cond_dim=16, latent_dim=4,
            encoder_hidden=(16,), decoder_hidden=(16,))


def smooth_cfg(**over) -> ModelConfig:
    base = dict(variant="full", prior="least_squares", agent_frame=True, decoder_basis="polynomial", mode_scorer=True)
    return ModelConfig(**{**base, **TINY, **over})


def test_least_squares_line_through_noisy_points_is_the_regression_line():
    past = torch.tensor([[[[0.0, 0.0], [1.0, 0.2], [2.0, -0.2], [3.0, 0.2], [4.0, -0.2]]]])
    valid = torch.ones(1, 1, 5, dtype=torch.bool)
    p_mean, t_mean, v = least_squares_line(past, valid, fit_steps=5)
    assert torch.allclose(p_mean, torch.tensor([[[2.0, 0.0]]]))
    assert torch.allclose(t_mean, torch.tensor([[2.0]]))
    # slope of y: sum((t - 2) * y) / sum((t - 2)^2) = (-2*0 - 1*0.2 + 0 + 1*0.2 + 2*-0.2) / 10 = -0.04
    assert torch.allclose(v, torch.tensor([[[1.0, -0.04]]]), atol=1e-6)


def test_least_squares_line_uses_only_the_last_valid_steps():
    past = torch.tensor([[[[9.0, 9.0], [0.0, 0.0], [1.0, 0.0], [2.0, 0.0], [3.0, 0.0]]]])
    valid = torch.tensor([[[True, True, True, False, True]]])
    _, _, v = least_squares_line(past, valid, fit_steps=3)  # steps 1, 2, 4 at x = 0, 1, 3
    assert torch.allclose(v, torch.tensor([[[1.0, 0.0]]]), atol=1e-6)


def test_a_single_observation_has_zero_velocity():
    past = torch.tensor([[[[5.0, 1.0]] * 5]])
    valid = torch.tensor([[[False, False, False, False, True]]])
    _, _, v = least_squares_line(past, valid, fit_steps=5)
    assert torch.all(v == 0)


def test_polynomial_basis_is_zero_at_present_and_one_at_the_horizon():
    basis = polynomial_basis(10, 3)
    assert basis.shape == (10, 3)
    assert torch.allclose(basis[-1], torch.ones(3))
    assert math.isclose(float(basis[0, 1]), 0.01, rel_tol=1e-6)  # (1/10)^2


def test_zero_decoder_predicts_the_least_squares_line():
    model = build_model(smooth_cfg(), INPUTS).eval()
    for branch in model.branches.values():
        torch.nn.init.zeros_(branch.decoder.net.out.weight)
        torch.nn.init.zeros_(branch.decoder.net.out.bias)
    batch = synthetic_batch(INPUTS, batch_size=1, num_agents=3, with_targets=False)
    t = torch.arange(5, dtype=torch.float32)
    batch["bev_past_m"][0, 0] = torch.stack([2.0 * t, 0.5 * t], dim=-1)  # 5 m/s, 1.25 m/s per 0.4 s step
    batch["past_valid"][0, 0] = True
    got = model.predict(batch, "bev", 1)[0][0, 0, 0]
    ahead = 4 + torch.arange(1, 11, dtype=torch.float32)
    assert torch.allclose(got, torch.stack([2.0 * ahead, 0.5 * ahead], dim=-1), atol=1e-4)


@pytest.mark.parametrize("floor_m", [0.0, ADAPTIVE_MEAS_FLOOR_M])
def test_zero_decoder_predicts_the_kalman_cv_baseline_and_frontal_keeps_the_line(floor_m):
    """With ``prior: kalman_cv`` a zero residual is exactly the ``kalman_cv`` baseline (the noise
    the build filled in from config/kalman_noise.yaml), per class; the pixel view keeps the line.
    With an adaptive floor it is ``kalman_cv_adaptive``, which differs on the clean, turning car."""
    model = build_model(smooth_cfg(prior="kalman_cv", prior_kalman_adaptive_floor_m=floor_m), INPUTS).eval()
    assert len(model.cfg.prior_kalman_meas_std_m) == 6  # filled in and stored in the checkpoint
    assert model.branches["frontal"].prior == "least_squares"
    for branch in model.branches.values():
        torch.nn.init.zeros_(branch.decoder.net.out.weight)
        torch.nn.init.zeros_(branch.decoder.net.out.bias)
    batch = synthetic_batch(INPUTS, batch_size=1, num_agents=3, with_targets=False)
    t = torch.arange(5, dtype=torch.float32)
    batch["bev_past_m"][0, 0] = torch.stack([2.0 * t + 0.3 * (-1) ** t, 0.5 * t], dim=-1)  # noisy track
    batch["bev_past_m"][0, 1] = torch.stack([1.2 * t, 0.1 * t ** 2], dim=-1)
    batch["past_valid"][0, :2] = True
    batch["class_ids"][0, :2] = torch.tensor([3, 0])  # a pedestrian and a car: different noise
    got = model.predict(batch, "bev", 1)[0][0, :2, 0].numpy()
    noise = load_kalman_noise()
    want = kalman_cv_forecast(batch["bev_past_m"][0, :2].numpy(), batch["past_valid"][0, :2].numpy(),
                              batch["class_ids"][0, :2].numpy(), INPUTS.dt_s, 10, noise.kalman_cv,
                              adaptive_floor_m=floor_m)[:, 0]
    np.testing.assert_allclose(got, want, atol=1e-4)
    fixed = kalman_cv_forecast(batch["bev_past_m"][0, 1:2].numpy(), batch["past_valid"][0, 1:2].numpy(),
                               batch["class_ids"][0, 1:2].numpy(), INPUTS.dt_s, 10, noise.kalman_cv)[0, 0]
    assert (np.abs(got[1] - fixed).max() > 0.1) == (floor_m > 0)


def test_agent_frame_makes_the_top_down_prediction_rotation_equivariant():
    """Rotating an isolated agent's whole past rotates its prediction (no Env/Soc, so nothing else
    in the scene breaks the symmetry)."""
    torch.manual_seed(0)
    model = build_model(smooth_cfg(variant="trajectory_only", modalities=("bev",)), INPUTS).eval()
    batch = synthetic_batch(INPUTS, batch_size=1, num_agents=1, modalities=("bev",), with_rasters=False,
                            with_targets=False)
    t = torch.arange(5, dtype=torch.float32)
    batch["bev_past_m"][0, 0] = torch.stack([3.0 + 1.5 * t, -2.0 + 0.3 * t ** 1.5], dim=-1)
    batch["past_valid"][:] = True
    angle = 0.7
    R = torch.tensor([[math.cos(angle), -math.sin(angle)], [math.sin(angle), math.cos(angle)]])
    rotated = dict(batch, bev_past_m=batch["bev_past_m"] @ R.T)
    a = model.predict(batch, "bev", 1)[0]
    b = model.predict(rotated, "bev", 1)[0]
    assert torch.allclose(a @ R.T, b, atol=1e-4)


def test_final_step_errors_take_the_last_valid_step():
    pred = torch.tensor([[[[0.0, 0.0], [3.0, 4.0], [9.0, 9.0]], [[0.0, 0.0], [0.0, 1.0], [0.0, 0.0]]]])  # (1, M=2, T=3, 2)
    target = torch.zeros(1, 3, 2)
    step_mask = torch.tensor([[True, True, False]])
    assert torch.allclose(final_step_errors(pred, target, step_mask), torch.tensor([[5.0, 1.0]]))


def test_mode_score_loss_is_small_when_the_closest_candidate_gets_the_mass():
    candidates = torch.tensor([[[[5.0, 0.0]] * 2, [[1.0, 0.0]] * 2]])  # (1, M=2, T=2, 2): candidate 1 is closer
    target = torch.zeros(1, 2, 2)
    mask = torch.ones(1, 2, dtype=torch.bool)
    right = mode_score_loss(torch.tensor([[-5.0, 5.0]]), candidates, target, mask, torch.ones(1, dtype=torch.bool))
    wrong = mode_score_loss(torch.tensor([[5.0, -5.0]]), candidates, target, mask, torch.ones(1, dtype=torch.bool))
    assert float(right) == pytest.approx(math.log1p(math.exp(-10.0)), rel=1e-3)  # float32
    assert float(wrong) == pytest.approx(10.0 + math.log1p(math.exp(-10.0)), rel=1e-5)


def test_published_modes_start_with_z0_and_probabilities_sum_to_one():
    torch.manual_seed(0)
    model = build_model(smooth_cfg(), INPUTS).eval()
    batch = synthetic_batch(INPUTS, batch_size=1, num_agents=4, with_targets=False)
    from crossmodal_ros.core.model_inputs import ModelInputs

    inputs = ModelInputs(**{k: v[0].numpy() for k, v in batch.items() if k in ModelInputs.__dataclass_fields__})
    samples, modes, probs, handed_off = model.predict_window_modes(inputs, "bev", 20, 6, torch.Generator().manual_seed(1))
    assert samples.shape == (4, 20, 10, 2) and modes.shape == (4, 6, 10, 2) and probs.shape == (4, 6)
    assert not handed_off.any()  # no handoff without a checkpoint entry
    np.testing.assert_allclose(probs.sum(axis=1), 1.0, rtol=1e-5)
    assert np.all(np.diff(probs, axis=1) <= 1e-7)  # most probable first
    z0 = model.predict(batch, "bev", 1)[0][0, :, 0].numpy()
    np.testing.assert_allclose(samples[:, 0], z0, atol=1e-5)
    # z = 0 is one of the modes
    assert np.all(np.isclose(modes, z0[:, None], atol=1e-5).all(axis=(2, 3)).any(axis=1))


def test_mode_samples_build_the_modes_from_more_draws_and_keep_the_first_samples():
    torch.manual_seed(0)
    model = build_model(smooth_cfg(), INPUTS).eval()
    batch = synthetic_batch(INPUTS, batch_size=1, num_agents=3, with_targets=False)
    samples, modes, probs = model.predict_modes(batch, "bev", 5, 4, torch.Generator().manual_seed(2), 1.0, 30)
    assert samples.shape == (1, 3, 5, 10, 2) and modes.shape == (1, 3, 4, 10, 2) and probs.shape == (1, 3, 4)
    same, _, _ = model.predict_modes(batch, "bev", 30, 4, torch.Generator().manual_seed(2), 1.0)
    np.testing.assert_allclose(samples, same[:, :, :5], atol=1e-6)  # the same draws, the first five published
    # with mode_samples = num_samples (or 0) the modes are those of the samples themselves
    _, m0, p0 = model.predict_modes(batch, "bev", 30, 4, torch.Generator().manual_seed(2), 1.0, 0)
    _, m30, p30 = model.predict_modes(batch, "bev", 30, 4, torch.Generator().manual_seed(2), 1.0, 30)
    np.testing.assert_array_equal(m0, m30)
    np.testing.assert_array_equal(p0, p30)
    _, m_from_30, _ = model.predict_modes(batch, "bev", 5, 4, torch.Generator().manual_seed(2), 1.0, 30)
    np.testing.assert_allclose(m_from_30, m30, atol=1e-6)  # modes from all 30 draws, not from the 5 samples


def test_latent_scale_zero_makes_every_sample_the_z0_prediction_and_one_is_the_prior():
    torch.manual_seed(0)
    model = build_model(smooth_cfg(), INPUTS).eval()
    batch = synthetic_batch(INPUTS, batch_size=2, num_agents=3, with_targets=False)
    with torch.no_grad():
        z0, _ = model.predict(batch, "bev", 1)
        collapsed, _ = model.predict(batch, "bev", 5, latent_scale=0.0)
        prior, _ = model.predict(batch, "bev", 5, generator=torch.Generator().manual_seed(3))
        scale_one, _ = model.predict(batch, "bev", 5, generator=torch.Generator().manual_seed(3), latent_scale=1.0)
    assert torch.allclose(collapsed, z0.expand_as(collapsed), atol=1e-6)
    assert torch.equal(prior, scale_one)


def test_mode_candidates_are_the_modes_predict_modes_ranks():
    torch.manual_seed(0)
    model = build_model(smooth_cfg(), INPUTS).eval()
    batch = synthetic_batch(INPUTS, batch_size=1, num_agents=3, with_targets=False)
    _, modes, _ = model.predict_modes(batch, "bev", 12, 4, torch.Generator().manual_seed(3))
    with torch.no_grad():
        c, last, _, frame = model.conditions(batch, ("bev",))["bev"]
        samples, cands = model.mode_candidates(c, last, frame, "bev", 12, 4, torch.Generator().manual_seed(3))
    assert samples.shape == (1, 3, 12, 10, 2) and cands.shape == (1, 3, 4, 10, 2)
    np.testing.assert_allclose(cands[:, :, 0], samples[:, :, 0])  # z = 0 first
    for a in range(3):  # the same set, in the head's order
        matched = np.isclose(modes[0, a][:, None], cands[0, a][None], atol=1e-6).all(axis=(2, 3))
        assert matched.any(axis=1).all() and matched.any(axis=0).all()


def handoff_model_and_batch():
    torch.manual_seed(0)
    model = build_model(smooth_cfg(prior="kalman_cv"), INPUTS).eval()
    batch = synthetic_batch(INPUTS, batch_size=1, num_agents=3, with_targets=False)
    t = torch.arange(5, dtype=torch.float32)
    batch["bev_past_m"][0, 0] = torch.stack([1.2 * t, 0.3 * t], dim=-1)
    batch["bev_past_m"][0, 1] = torch.stack([8.0 + 2.0 * t, -3.0 + 0.0 * t], dim=-1)
    batch["past_valid"][0, :2] = True
    batch["class_ids"][0, :2] = torch.tensor([3, 0])  # a pedestrian (handed off) and a car (kept)
    return model, batch


def test_handoff_replaces_the_top_mode_with_the_adaptive_filter_and_keeps_the_rest():
    """Pedestrians handed off (threshold inf): the most probable mode is ``kalman_cv_adaptive``;
    the other modes, the samples and the probabilities stay; the car is untouched, and ``predict`` /
    ``predict_modes`` (the raw model) ignore the handoff."""
    model, batch = handoff_model_and_batch()
    gen = lambda: torch.Generator().manual_seed(3)  # noqa: E731
    s0, m0, p0 = model.predict_modes(batch, "bev", 8, 3, gen())
    model.handoff = Handoff.from_classes({"pedestrian": math.inf})
    s1, m1, p1 = model.predict_modes(batch, "bev", 8, 3, gen())
    np.testing.assert_array_equal(s1, s0)
    np.testing.assert_array_equal(m1, m0)
    np.testing.assert_array_equal(p1, p0)
    handed, toward = model.apply_handoff(batch, "bev", m0)
    np.testing.assert_array_equal(toward, [[1.0, 0.0, 0.0]])  # the pedestrian handed off, the rest untouched
    noise = load_kalman_noise()
    want = kalman_cv_forecast(batch["bev_past_m"][0, :1].numpy(), batch["past_valid"][0, :1].numpy(),
                              np.array([3]), INPUTS.dt_s, 10, noise.kalman_cv, adaptive_floor_m=ADAPTIVE_MEAS_FLOOR_M)
    np.testing.assert_allclose(handed[0, 0, 0], want[0, 0], atol=1e-4)
    assert np.abs(m0[0, 0, 0] - want[0, 0]).max() > 1e-3  # the model's own top mode was not the filter's
    np.testing.assert_array_equal(handed[0, 0, 1:], m0[0, 0, 1:])
    np.testing.assert_array_equal(handed[0, 1:], m0[0, 1:])


def test_toward_filter_moves_the_top_mode_that_fraction_of_the_way_and_keeps_the_rest():
    """A car with ``toward_filter`` 0.25: its most probable mode is 0.75 model + 0.25 filter, step by
    step; its other modes and the unnamed classes are untouched, and its fraction is returned."""
    model, batch = handoff_model_and_batch()
    _, m0, _ = model.predict_modes(batch, "bev", 8, 3, torch.Generator().manual_seed(3))
    model.handoff = Handoff.from_classes({}, {}, {"car": 0.25})
    moved, toward = model.apply_handoff(batch, "bev", m0)
    np.testing.assert_array_equal(toward, [[0.0, 0.25, 0.0]])
    noise = load_kalman_noise()
    filt = kalman_cv_forecast(batch["bev_past_m"][0, 1:2].numpy(), batch["past_valid"][0, 1:2].numpy(),
                              np.array([0]), INPUTS.dt_s, 10, noise.kalman_cv, adaptive_floor_m=ADAPTIVE_MEAS_FLOOR_M)
    np.testing.assert_allclose(moved[0, 1, 0], 0.75 * m0[0, 1, 0] + 0.25 * filt[0, 0], atol=1e-4)
    np.testing.assert_array_equal(moved[0, 1, 1:], m0[0, 1, 1:])
    np.testing.assert_array_equal(moved[0, 0], m0[0, 0])


def test_handoff_survives_the_checkpoint():
    from crossmodal_ros.core.handoff import handoff_entry
    from crossmodal_ros.inference.checkpoint import make_checkpoint, model_from_checkpoint

    model, _ = handoff_model_and_batch()
    ckpt = make_checkpoint(model, model.cfg, INPUTS)
    assert model_from_checkpoint(ckpt).handoff is None
    ckpt["handoff"] = handoff_entry(Handoff.from_classes({"pedestrian": math.inf, "car": 0.05}, {}, {"cyclist": 0.5}),
                                    "test")
    np.testing.assert_array_equal(model_from_checkpoint(ckpt).handoff.below_m, [0.05, 0, 0, math.inf, 0, 0])
    np.testing.assert_array_equal(model_from_checkpoint(ckpt).handoff.toward_filter, [0, 0, 0, 0, 0.5, 0])


def test_mode_centres_around_z0_are_z0_and_centres_around_it_of_the_same_draws():
    """``mode_centres: around_z0``: the same draws as "free"; candidate 0 is still z = 0, the others
    are ``core.modes.centres_around`` of the other draws with z = 0 fixed."""
    from crossmodal_ros.core.modes import centres_around

    torch.manual_seed(0)
    free = build_model(smooth_cfg(), INPUTS).eval()
    around = build_model(smooth_cfg(mode_centres="around_z0"), INPUTS).eval()
    around.load_state_dict(free.state_dict())
    batch = synthetic_batch(INPUTS, batch_size=1, num_agents=3, with_targets=False)
    with torch.no_grad():
        c, last, _, frame = around.conditions(batch, ("bev",))["bev"]
        samples, cands = around.mode_candidates(c, last, frame, "bev", 12, 4, torch.Generator().manual_seed(3))
        free_samples, _ = free.mode_candidates(c, last, frame, "bev", 12, 4, torch.Generator().manual_seed(3))
    np.testing.assert_array_equal(samples, free_samples)
    np.testing.assert_allclose(cands[:, :, 0], samples[:, :, 0])
    expected = centres_around(samples[0, :, 1:], samples[0, :, 0], 3)
    np.testing.assert_allclose(cands[0, :, 1:], expected, atol=1e-6)


def test_mode_centres_must_be_known():
    from crossmodal_ros.networks.config import validate_model_config

    with pytest.raises(ValueError, match="mode_centres"):
        validate_model_config(smooth_cfg(mode_centres="nearest"))


def test_the_helper_thread_changes_where_the_neighbour_encoder_runs_not_what_the_model_predicts():
    torch.manual_seed(0)
    model = build_model(smooth_cfg(prior="kalman_cv"), INPUTS).eval()
    batch = synthetic_batch(INPUTS, batch_size=1, num_agents=6, modalities=("bev",), with_targets=False)
    threads = []
    model.branches["bev"].neighbour_encoder.register_forward_hook(
        lambda module, args, out: threads.append(threading.current_thread().name))

    def predict():
        return model.predict_modes(batch, "bev", 20, 6, torch.Generator().manual_seed(1))

    set_helper_thread(True)
    try:
        on = predict()
    finally:
        set_helper_thread(False)
    off = predict()
    assert threads[0].startswith("crossmodal_helper") and threads[1] == threading.current_thread().name
    for a, b in zip(on, off):
        np.testing.assert_array_equal(a, b)


def test_training_keeps_the_neighbour_encoder_on_the_calling_thread_and_its_gradients():
    torch.manual_seed(0)
    model = build_model(smooth_cfg(prior="kalman_cv"), INPUTS).train()
    batch = synthetic_batch(INPUTS, batch_size=1, num_agents=6)
    set_helper_thread(True)
    try:
        views = model(batch)["views"]["bev"]
    finally:
        set_helper_thread(False)
    views["pred"].sum().backward()
    lstm = model.branches["bev"].neighbour_encoder.lstm
    assert lstm.weight_ih_l0.grad is not None and lstm.weight_ih_l0.grad.abs().sum() > 0
