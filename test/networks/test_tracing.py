"""networks/tracing: traces replace the networks only where they give the eager outputs exactly."""

import logging

import numpy as np
import pytest
import torch

from crossmodal_ros.core.model_inputs import InputsConfig
from crossmodal_ros.networks.config import ModelConfig
from crossmodal_ros.networks.registry import build_model
from crossmodal_ros.networks.tracing import recorded_inputs, restore_parts, trace_parts
from crossmodal_ros.training.synthetic_batch import synthetic_batch

INPUTS = InputsConfig()
TINY = dict(cnn_channels=(4, 4, 8, 16), node_dim=16, gnn_dim=16, cond_dim=16, latent_dim=4,
            encoder_hidden=(16,), decoder_hidden=(16,), prior="kalman_cv", agent_frame=True,
            decoder_basis="polynomial", mode_scorer=True)


def tiny_model(**over):
    torch.manual_seed(0)
    return build_model(ModelConfig(**{"variant": "full", **TINY, **over}), INPUTS).eval()


def batch(agents: int, seed: int = 0):
    return synthetic_batch(INPUTS, batch_size=1, num_agents=agents, seed=seed, with_targets=False)


def predict(model, b, samples=20):
    return model.predict_modes(b, "bev", samples, 6, torch.Generator().manual_seed(1))


def traced_model(model, agents=2, samples=20):
    with recorded_inputs(model) as recorded:
        predict(model, batch(agents), samples)
    return trace_parts(model, recorded)


def test_every_bev_network_is_traced_and_predictions_stay_identical_at_other_sizes():
    model = tiny_model()
    eager = {k: predict(model, batch(k, seed=k)) for k in (1, 9, 33)}
    replaced = traced_model(model, agents=2)
    assert {p for m, p in replaced if m == "bev"} == {"external", "target_encoder", "neighbour_encoder", "gnn",
                                                      "decoder", "scorer"}
    assert isinstance(model.branches["bev"].gnn, torch.jit.ScriptModule)
    for k, before in eager.items():
        for a, b in zip(before, predict(model, batch(k, seed=k))):
            np.testing.assert_array_equal(a, b)


def test_a_different_sample_count_is_still_exact():
    model = tiny_model()
    before = predict(model, batch(5), samples=7)
    traced_model(model, samples=20)
    for a, b in zip(before, predict(model, batch(5), samples=7)):
        np.testing.assert_array_equal(a, b)


def test_restore_puts_the_eager_networks_back():
    model = tiny_model()
    gnn = model.branches["bev"].gnn
    restore_parts(model, traced_model(model))
    assert model.branches["bev"].gnn is gnn


def test_a_network_called_with_none_stays_eager():
    model = build_model(ModelConfig(variant="trajectory_only", modalities=("bev",),
                                    **{k: v for k, v in TINY.items() if k != "cnn_channels"}), INPUTS).eval()
    b = synthetic_batch(INPUTS, batch_size=1, num_agents=4, with_targets=False, modalities=("bev",), with_rasters=False)
    with recorded_inputs(model) as recorded:
        predict(model, b)
    replaced = trace_parts(model, recorded)
    assert ("bev", "target_encoder") not in replaced  # no map: its Omega input is None
    assert ("bev", "gnn") in replaced


def test_a_trace_that_differs_keeps_the_eager_network(monkeypatch, caplog):
    model = tiny_model()
    gnn = model.branches["bev"].gnn
    real_trace = torch.jit.trace

    def off_by_a_bit(module, args, **kw):
        traced = real_trace(module, args, **kw)
        return (lambda *a: traced(*a) + 1e-6) if module is gnn else traced

    monkeypatch.setattr(torch.jit, "trace", off_by_a_bit)
    with caplog.at_level(logging.WARNING):
        replaced = traced_model(model)
    assert ("bev", "gnn") not in replaced and model.branches["bev"].gnn is gnn
    assert "bev.gnn: its trace differs" in caplog.text


def test_a_failing_trace_keeps_the_eager_network(monkeypatch, caplog):
    model = tiny_model()
    decoder = model.branches["bev"].decoder

    def fail(module, args, **kw):
        raise RuntimeError("no tracer here")

    monkeypatch.setattr(torch.jit, "trace", fail)
    with caplog.at_level(logging.WARNING):
        assert traced_model(model) == {}
    assert model.branches["bev"].decoder is decoder and "not traced (RuntimeError: no tracer here)" in caplog.text


@pytest.mark.parametrize("samples", [1, 20])
def test_the_learned_predictor_gives_the_same_predictions_traced_or_not(tmp_path, samples):
    from crossmodal_ros.inference.checkpoint import make_checkpoint, save_checkpoint
    from crossmodal_ros.inference.learned_predictor import load_learned_predictor, warm_up_window

    cfg = ModelConfig(variant="full", **TINY)
    torch.manual_seed(0)
    path = tmp_path / "tiny.pt"
    save_checkpoint(path, make_checkpoint(build_model(cfg, INPUTS), cfg, INPUTS))
    traced, _, _ = load_learned_predictor(path, samples, torchscript=True)
    eager, _, _ = load_learned_predictor(path, samples, torchscript=False)
    assert isinstance(traced.model.branches["bev"].gnn, torch.jit.ScriptModule)
    window = warm_up_window(INPUTS)
    for branch in ("lidar", "rgb", "lidar"):  # successive cycles: tracing must not shift the latent draws
        a, b = traced.step(window, branch), eager.step(window, branch)
        np.testing.assert_array_equal(a.trajectories, b.trajectories)
        np.testing.assert_array_equal(a.scores, b.scores)
        if a.samples is not None:
            np.testing.assert_array_equal(a.samples, b.samples)
