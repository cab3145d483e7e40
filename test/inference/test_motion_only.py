"""The motion_only branch's predictor: a kinematic baseline by name or a tracks-only model."""

import pytest
import torch

from crossmodal_ros.core.model_inputs import InputsConfig
from crossmodal_ros.core.node_config import ModelSelectionConfig
from crossmodal_ros.core.types import BRANCH_LIDAR, BRANCH_MOTION_ONLY
from crossmodal_ros.inference.checkpoint import make_checkpoint, save_checkpoint
from crossmodal_ros.inference.learned_predictor import warm_up_window
from crossmodal_ros.inference.predictor_loading import (PredictorLoadError, load_motion_only, load_predictor,
                                                        sampling_settings_text)
from crossmodal_ros.networks.config import ModelConfig
from crossmodal_ros.networks.registry import build_model

TINY = dict(cnn_channels=(4, 4, 8, 16), node_dim=16, gnn_dim=16, cond_dim=16, latent_dim=4,
            encoder_hidden=(16,), decoder_hidden=(16,))


def _checkpoint(path, variant: str, name: str, **over):
    torch.manual_seed(0)
    over = {"modalities": ("bev",) if variant == "trajectory_only" else ("bev", "frontal"), **over}
    cfg = ModelConfig(variant=variant, **TINY, **over)
    ckpt = make_checkpoint(build_model(cfg, InputsConfig()), cfg, InputsConfig())
    ckpt["name"] = name
    save_checkpoint(path, ckpt)
    return path


@pytest.fixture(scope="module")
def checkpoints(tmp_path_factory):
    d = tmp_path_factory.mktemp("motion_only")
    return {"full": _checkpoint(d / "full.pt", "full", "tiny-full"),
            "tracks": _checkpoint(d / "tracks.pt", "trajectory_only", "tiny-tracks")}


def test_a_baseline_name_serves_motion_only_and_diagnostics_name_it(checkpoints):
    predictor, _, inputs = load_predictor(ModelSelectionConfig(checkpoint=str(checkpoints["full"]),
                                                               motion_only="kalman_cv"))
    window = warm_up_window(InputsConfig())
    assert predictor.backend_name(BRANCH_MOTION_ONLY) == "kalman_cv"
    assert predictor.step(window, BRANCH_MOTION_ONLY).backend == "kalman_cv"
    assert predictor.step(window, BRANCH_LIDAR).backend == "tiny-full:bev"


def test_a_tracks_only_checkpoint_serves_motion_only(checkpoints):
    predictor = load_motion_only(ModelSelectionConfig(motion_only=str(checkpoints["tracks"])), InputsConfig())
    pred = predictor.step(warm_up_window(InputsConfig()), BRANCH_MOTION_ONLY)
    assert pred.backend == "tiny-tracks:tracks"
    assert pred.trajectories.shape[0] == 2 and abs(float(pred.probabilities.sum(axis=1)[0]) - 1.0) < 1e-5


def test_a_model_that_needs_sensors_is_refused_for_motion_only(checkpoints):
    with pytest.raises(PredictorLoadError, match="not a tracks-only"):
        load_motion_only(ModelSelectionConfig(motion_only=str(checkpoints["full"])), InputsConfig())


def test_an_unknown_motion_only_choice_fails_in_one_line(tmp_path):
    with pytest.raises(PredictorLoadError, match="neither a baseline") as err:
        load_motion_only(ModelSelectionConfig(motion_only=str(tmp_path / "nope.pt")), InputsConfig())
    assert "\n" not in str(err.value)


def test_a_tracks_model_of_other_windows_is_refused(checkpoints):
    import dataclasses

    with pytest.raises(PredictorLoadError, match="observed_steps: 5 vs 8"):
        load_motion_only(ModelSelectionConfig(motion_only=str(checkpoints["tracks"])),
                         dataclasses.replace(InputsConfig(), observed_steps=8))


def test_each_model_runs_with_its_own_stored_settings(tmp_path):
    # the LiDAR model and the motion_only model keep the settings fitted for each (parameter 0)
    full = _checkpoint(tmp_path / "full.pt", "full", "tiny-full")
    tracks = _checkpoint(tmp_path / "tracks.pt", "trajectory_only", "tiny-tracks")
    for path, scale, temperature in ((full, 1.0, 1.2), (tracks, 0.75, 0.9)):
        ckpt = torch.load(path, weights_only=True)
        ckpt["inference"] = {"latent_scale": scale, "mode_temperature": temperature,
                             "mode_samples": 40 if path == full else 0}
        save_checkpoint(path, ckpt)
    predictor, _, _ = load_predictor(ModelSelectionConfig(checkpoint=str(full), motion_only=str(tracks)))
    inner = predictor.inner
    assert (inner.latent_scale, inner.mode_temperature) == (1.0, 1.2)
    assert (inner.motion_only.latent_scale, inner.motion_only.mode_temperature) == (0.75, 0.9)
    assert sampling_settings_text(predictor) == ("latent_scale 1, mode_temperature 1.2, modes from 40 draws, "
                                                 "kinematic handoff: none, TorchScript: 10 networks; "
                                                 "motion_only: latent_scale 0.75, mode_temperature 0.9, "
                                                 "modes from 20 draws, kinematic handoff: none, "
                                                 "TorchScript: 3 networks")
    given, _, _ = load_predictor(ModelSelectionConfig(checkpoint=str(full), motion_only=str(tracks), latent_scale=0.5))
    assert given.inner.latent_scale == 0.5 and given.inner.motion_only.latent_scale == 0.5


def test_model_checkpoint_takes_a_registry_name_as_motion_only_does():
    from crossmodal_ros.inference.predictor_loading import registry_model_file

    path = registry_model_file("crossmodal_tracks_v3")
    assert path is not None and path.is_file()
    by_name, name_a, _ = load_predictor(ModelSelectionConfig(checkpoint="crossmodal_tracks_v3"))
    _, name_b, _ = load_predictor(ModelSelectionConfig(checkpoint=str(path)))
    assert name_a == name_b and name_a != "constant_velocity"


def test_the_checkpoint_handoff_is_used_and_the_parameter_switches_it_off(tmp_path):
    from crossmodal_ros.core.handoff import Handoff, handoff_entry

    tracks = _checkpoint(tmp_path / "tracks.pt", "trajectory_only", "tiny-tracks", mode_scorer=True,
                         prior="kalman_cv")
    ckpt = torch.load(tracks, weights_only=True)
    ckpt["handoff"] = handoff_entry(Handoff.from_classes({"cyclist": float("inf")}, {"pedestrian": True}), "test")
    save_checkpoint(tracks, ckpt)
    on, _, _ = load_predictor(ModelSelectionConfig(checkpoint=str(tracks)))
    assert "kinematic handoff: pedestrian: short tracks; cyclist: every agent" in sampling_settings_text(on)
    off, _, _ = load_predictor(ModelSelectionConfig(checkpoint=str(tracks), kinematic_handoff=False))
    assert off.inner.model.handoff is None


def test_the_handed_off_agents_are_marked_and_get_the_filter_path(tmp_path):
    import numpy as np

    from crossmodal_ros.core.handoff import Handoff, handoff_entry
    from crossmodal_ros.core.predictor import baseline_predictor
    from crossmodal_ros.inference.learned_predictor import warm_up_window

    tracks = _checkpoint(tmp_path / "tracks.pt", "trajectory_only", "tiny-tracks", mode_scorer=True,
                         prior="kalman_cv")
    ckpt = torch.load(tracks, weights_only=True)
    ckpt["handoff"] = handoff_entry(Handoff.from_classes({"pedestrian": float("inf")}), "test")
    save_checkpoint(tracks, ckpt)
    predictor, _, inputs = load_predictor(ModelSelectionConfig(checkpoint=str(tracks)))
    window = warm_up_window(inputs)  # a car (class 0) and a pedestrian (class 3)
    got = predictor.step(window, "lidar")
    np.testing.assert_array_equal(got.handed_off, [False, True])
    want = baseline_predictor("kalman_cv_adaptive", inputs.predicted_steps).step(window, "lidar")
    np.testing.assert_allclose(got.trajectories[1, 0], want.trajectories[1, 0], atol=1e-3)



def test_a_class_moved_toward_the_filter_is_marked_apart_from_the_handed_off(tmp_path):
    """Cars moved 0.5 of the way, pedestrians handed off: two masks, one agent each; the car's top
    mode lies halfway between the model's own (no handoff) and the filter's path."""
    import numpy as np

    from crossmodal_ros.core.handoff import Handoff, handoff_entry
    from crossmodal_ros.core.predictor import baseline_predictor
    from crossmodal_ros.inference.learned_predictor import warm_up_window

    tracks = _checkpoint(tmp_path / "tracks.pt", "trajectory_only", "tiny-tracks", mode_scorer=True,
                         prior="kalman_cv")
    ckpt = torch.load(tracks, weights_only=True)
    ckpt["handoff"] = handoff_entry(Handoff.from_classes({"pedestrian": float("inf")}, {}, {"car": 0.5}), "test")
    save_checkpoint(tracks, ckpt)
    predictor, _, inputs = load_predictor(ModelSelectionConfig(checkpoint=str(tracks)))
    plain, _, _ = load_predictor(ModelSelectionConfig(checkpoint=str(tracks), kinematic_handoff=False))
    window = warm_up_window(inputs)  # a car (class 0) and a pedestrian (class 3)
    got = predictor.step(window, "lidar")
    np.testing.assert_array_equal(got.handed_off, [False, True])
    np.testing.assert_array_equal(got.moved_toward_filter, [True, False])
    own = plain.step(window, "lidar").trajectories[0, 0]
    filt = baseline_predictor("kalman_cv_adaptive", inputs.predicted_steps).step(window, "lidar").trajectories[0, 0]
    np.testing.assert_allclose(got.trajectories[0, 0], 0.5 * own + 0.5 * filt, atol=1e-3)

def test_with_one_sample_the_handed_off_agent_still_gets_the_filter_path(tmp_path):
    """``model.num_samples`` 1 leaves the scorer out (one mode, the z = 0 sample), but the handoff
    still sets a handed-off agent's published path, as with the scored modes: the single path a
    planner gets for a pedestrian is the filter's, and only the handed-off agent is marked."""
    import numpy as np

    from crossmodal_ros.core.handoff import Handoff, handoff_entry
    from crossmodal_ros.core.predictor import baseline_predictor
    from crossmodal_ros.inference.learned_predictor import warm_up_window

    tracks = _checkpoint(tmp_path / "tracks.pt", "trajectory_only", "tiny-tracks", mode_scorer=True,
                         prior="kalman_cv")
    ckpt = torch.load(tracks, weights_only=True)
    ckpt["handoff"] = handoff_entry(Handoff.from_classes({"pedestrian": float("inf")}), "test")
    save_checkpoint(tracks, ckpt)
    predictor, _, inputs = load_predictor(ModelSelectionConfig(checkpoint=str(tracks), num_samples=1))
    window = warm_up_window(inputs)  # a car (class 0) and a pedestrian (class 3)
    got = predictor.step(window, "lidar")
    assert got.trajectories.shape[1] == 1 and got.samples is None
    np.testing.assert_array_equal(got.handed_off, [False, True])
    want = baseline_predictor("kalman_cv_adaptive", inputs.predicted_steps).step(window, "lidar")
    np.testing.assert_allclose(got.trajectories[1, 0], want.trajectories[1, 0], atol=1e-3)
    unhanded, _, _ = load_predictor(ModelSelectionConfig(checkpoint=str(tracks), num_samples=1,
                                                         kinematic_handoff=False))
    plain = unhanded.step(window, "lidar")
    np.testing.assert_allclose(got.trajectories[0], plain.trajectories[0], atol=1e-6)  # the car: the model's
    assert plain.handed_off is None


def _window_with_an_agent_behind():
    """The warm-up window (two agents ahead of the camera) and a third, a car 10-14 m behind the
    ego speeding up away from it: the frontal camera cannot see it, and its filtered forecast
    differs from constant velocity."""
    import dataclasses

    import numpy as np

    from crossmodal_ros.core.windows import nearest_neighbors

    window = warm_up_window(InputsConfig())
    a = window.agents
    T = a.past_xy_m.shape[1]
    behind = np.stack([-10.0 - np.linspace(0.0, 2.0, T) ** 2, np.full(T, 0.5)], axis=1)[None]
    past = np.concatenate([a.past_xy_m, behind])
    agents = dataclasses.replace(
        a, track_ids=np.append(a.track_ids, 3), class_ids=np.append(a.class_ids, 0), past_xy_m=past,
        past_yaw_rad=np.concatenate([a.past_yaw_rad, np.full((1, T), np.pi)]),
        past_valid=np.concatenate([a.past_valid, np.ones((1, T), bool)]),
        extent_m=np.concatenate([a.extent_m, [[4.0, 1.8, 1.5]]]), z_m=np.append(a.z_m, 0.75),
        neighbor_idx=nearest_neighbors(past[:, -1], a.neighbor_idx.shape[1]))
    return dataclasses.replace(window, agents=agents)


@pytest.mark.parametrize("motion_only", ["kalman_cv", "tracks"])
def test_agents_the_camera_does_not_see_get_the_motion_only_forecast_on_rgb(checkpoints, motion_only):
    import numpy as np

    from crossmodal_ros.core.constant_velocity import constant_velocity_forecast
    from crossmodal_ros.core.types import BRANCH_RGB

    spec = str(checkpoints["tracks"]) if motion_only == "tracks" else motion_only
    select = ModelSelectionConfig(checkpoint=str(checkpoints["full"]), motion_only=spec)
    window = _window_with_an_agent_behind()
    rgb = load_predictor(select)[0].step(window, BRANCH_RGB)
    # a second node with the same seed: its motion-only predictor draws what the first one's did
    alone = load_predictor(select)[0].inner.motion_only.step(window, BRANCH_MOTION_ONLY)
    assert rgb.backend == "tiny-full:frontal"
    k = min(rgb.trajectories.shape[1], alone.trajectories.shape[1])
    np.testing.assert_allclose(rgb.trajectories[2, :k], alone.trajectories[2, :k], atol=1e-5)
    np.testing.assert_allclose(rgb.probabilities[2, :k], alone.probabilities[2, :k], atol=1e-5)
    assert rgb.probabilities[2, k:].sum() == 0.0
    assert np.isnan(rgb.frontal_px[2]).all() and bool(rgb.motion_only[2])  # the camera branch did not serve it
    a = window.agents
    cv = constant_velocity_forecast(a.past_xy_m[2:], a.past_valid[2:], window.dt_s, rgb.trajectories.shape[2])
    assert not np.allclose(rgb.trajectories[2, 0], cv[0, 0], atol=0.05)  # what it got before


def test_a_camera_branch_in_metres_serves_rgb_and_the_agents_it_cannot_see_get_motion_only(tmp_path, checkpoints):
    import numpy as np

    from crossmodal_ros.core.types import BRANCH_RGB

    from crossmodal_ros.core.inputs import build_model_inputs

    path = _checkpoint(tmp_path / "cam.pt", "full", "tiny-cam", modalities=("bev", "frontal", "frontal_m"))
    select = ModelSelectionConfig(checkpoint=str(path), motion_only=str(checkpoints["tracks"]))
    window = _window_with_an_agent_behind()
    rgb = load_predictor(select)[0].step(window, BRANCH_RGB)
    assert rgb.backend == "tiny-cam:frontal_m"
    seen = build_model_inputs(window, InputsConfig(), ("frontal",)).frontal_valid
    np.testing.assert_array_equal(seen, [False, True, False])  # the car's bottom is below the image at 5 m
    np.testing.assert_array_equal(rgb.motion_only, ~seen)
    assert rgb.frontal_px is None and np.isfinite(rgb.trajectories).all()
