"""Every variant builds, trains-forwards and predicts with the contract's shapes."""

import dataclasses

import pytest
import torch

from crossmodal_ros.core.model_inputs import InputsConfig
from crossmodal_ros.networks.registry import build_model
from crossmodal_ros.networks.variants import VARIANTS
from crossmodal_ros.networks.config import ModelConfig
from crossmodal_ros.training.synthetic_batch import synthetic_batch

TINY = dict(cnn_channels=(4, 8, 8, 16), node_dim=16, gnn_dim=16, cond_dim=16, latent_dim=4,
            encoder_hidden=(32,), decoder_hidden=(32, 32))
INPUTS = InputsConfig()


def tiny_cfg(variant: str) -> ModelConfig:
    return ModelConfig(variant=variant, **TINY)


@pytest.mark.parametrize("variant", sorted(VARIANTS))
def test_forward_and_predict_shapes(variant):
    torch.manual_seed(0)
    model = build_model(tiny_cfg(variant), INPUTS)
    mods = model.modalities
    batch = synthetic_batch(INPUTS, batch_size=2, num_agents=5, modalities=mods,
                            with_rasters=model.spec.use_env)
    out = model(batch, num_samples=3)
    T = INPUTS.predicted_steps
    assert set(out["views"]) == set(mods)
    for m, v in out["views"].items():
        assert v["pred"].shape == (2, 5, 3, T, 2)
        assert v["target"].shape == (2, 5, T, 2)
        assert v["mu"].shape == v["logvar"].shape == (2, 5, 4)
        assert torch.isfinite(v["pred"]).all()
    if model.spec.cross_terms and len(mods) > 1:
        assert set(out["cross"]) == {"bev|frontal", "frontal|bev"}
    else:
        assert out["cross"] == {}
    model.eval()
    for m in mods:
        for n in (1, 7):
            pos, mask = model.predict(batch, m, num_samples=n)
            assert pos.shape == (2, 5, n, T, 2) and mask.shape == (2, 5)
            assert torch.isfinite(pos).all()


def test_single_modality_inputs_suffice_for_predict():
    """The LiDAR branch needs no frontal tensors (and vice versa)."""
    model = build_model(tiny_cfg("full"), INPUTS).eval()
    bev_only = synthetic_batch(INPUTS, modalities=("bev",), with_targets=False)
    fr_only = synthetic_batch(INPUTS, modalities=("frontal",), with_targets=False)
    assert model.predict(bev_only, "bev", 1)[0].shape[2] == 1
    assert model.predict(fr_only, "frontal", 2)[0].shape[2] == 2


def test_z_zero_for_single_sample_and_offsets_from_last_position():
    model = build_model(tiny_cfg("full"), INPUTS).eval()
    batch = synthetic_batch(INPUTS, with_targets=False)
    a = model.predict(batch, "bev", 1)[0]
    b = model.predict(batch, "bev", 1)[0]
    assert torch.equal(a, b)  # z = 0 is deterministic
    # N > 1 draws z ~ N(0, I): samples differ
    many = model.predict(batch, "bev", 5, generator=torch.Generator().manual_seed(1))[0]
    assert not torch.allclose(many[:, :, 0], many[:, :, 1])


def test_padded_agents_do_not_change_real_agents():
    """Adding padded agents (no valid past, -1 neighbours) leaves the real ones' outputs alone."""
    model = build_model(tiny_cfg("full"), INPUTS).eval()
    batch = synthetic_batch(INPUTS, batch_size=1, num_agents=4, with_targets=False)
    padded = {}
    for key, v in batch.items():
        if v.dim() >= 2 and v.shape[1] == 4 and key not in ("bev_static", "bev_flow", "frontal_static", "frontal_flow"):
            pad = torch.zeros((1, 2) + tuple(v.shape[2:]), dtype=v.dtype)
            if key == "neighbor_idx":
                pad -= 1
            padded[key] = torch.cat([v, pad], dim=1)
        else:
            padded[key] = v
    a = model.predict(batch, "bev", 1)[0]
    b = model.predict(padded, "bev", 1)[0][:, :4]
    assert torch.allclose(a, b, atol=1e-5)


def test_channel_counts_follow_inputs_config():
    cfg = dataclasses.replace(INPUTS, bev=dataclasses.replace(INPUTS.bev, semantic_channels=False),
                              frontal=dataclasses.replace(INPUTS.frontal, static_source="image"))
    model = build_model(tiny_cfg("full"), cfg)
    assert model.cfg.bev_static_channels == 3 and model.cfg.frontal_static_channels == 3
    batch = synthetic_batch(cfg, bev_channels=3, frontal_channels=3)
    model(batch, num_samples=2)


def test_unknown_variant_is_a_clear_error():
    with pytest.raises(ValueError, match="unknown model variant"):
        build_model(ModelConfig(variant="nope"), INPUTS)


def test_zero_residual_decoder_is_constant_velocity():
    """With cv_residual, a decoder that outputs 0 predicts exactly the CV baseline."""
    import numpy as np

    from crossmodal_ros.core.constant_velocity import constant_velocity_forecast

    model = build_model(tiny_cfg("full"), INPUTS).eval()
    for branch in model.branches.values():
        torch.nn.init.zeros_(branch.decoder.net.out.weight)
        torch.nn.init.zeros_(branch.decoder.net.out.bias)
    batch = synthetic_batch(INPUTS, batch_size=1, num_agents=5, with_targets=False)
    batch["past_valid"][0, 2, 3:] = False  # last valid step is 2 steps before the end
    batch["past_valid"][0, 3, :4] = False  # a single valid step: stays put
    for view, key in (("bev", "bev_past_m"), ("frontal", "frontal_past_px")):
        got = model.predict(batch, view, 1)[0][0].numpy()
        want = constant_velocity_forecast(batch[key][0].numpy(), batch["past_valid"][0].numpy(), INPUTS.dt_s,
                                          INPUTS.predicted_steps)
        assert np.allclose(got, want, atol=1e-3), view


def test_trajectory_only_is_translation_invariant():
    model = build_model(tiny_cfg("trajectory_only"), INPUTS).eval()
    batch = synthetic_batch(INPUTS, modalities=("bev",), with_rasters=False, with_targets=False)
    shifted = dict(batch, bev_past_m=batch["bev_past_m"] + torch.tensor([123.0, -45.0]))
    a = model.predict(batch, "bev", 1)[0]
    b = model.predict(shifted, "bev", 1)[0]
    assert torch.allclose(a + torch.tensor([123.0, -45.0]), b, atol=1e-3)


def test_trained_z0_prediction_is_the_n1_prediction():
    """``pred_zero`` (what the z = 0 loss term sees) decodes to exactly what ``predict`` serves at N = 1."""
    torch.manual_seed(0)
    model = build_model(tiny_cfg("full"), INPUTS).eval()
    batch = synthetic_batch(INPUTS, batch_size=2, num_agents=4, modalities=model.modalities)
    with torch.no_grad():
        out = model(batch, num_samples=2, zero_z=True)
    for m, v in out["views"].items():
        branch = model.branches[m]
        _, last, _ = branch.condition(batch)
        served, _ = model.predict(batch, m, num_samples=1)
        from_training = (v["pred_zero"] + branch.baseline_offsets(batch).unsqueeze(2)) * branch.scale \
            + last.reshape(2, 4, 1, 1, 2)
        assert v["pred_zero"].shape == (2, 4, 1, INPUTS.predicted_steps, 2)
        torch.testing.assert_close(from_training, served)
