"""The handoff fit on hand-made per-agent errors: exact objectives and the chosen settings."""

import math

import numpy as np
import pytest

from crossmodal_ros.core.types import AGENT_CLASSES
from crossmodal_ros.core.handoff import Handoff
from crossmodal_ros.tools.fit_handoff import fit, fit_toward_filter, moved_fde, objective, score

CAR, PED, CYC = AGENT_CLASSES.index("car"), AGENT_CLASSES.index("pedestrian"), AGENT_CLASSES.index("cyclist")


def rows(class_id, meas_std_m, short, top, handed, recording=None):
    return {"class_id": np.array(class_id), "meas_std_m": np.array(meas_std_m, float), "short": np.array(short),
            "top": np.array(top, float)[:, None].repeat(4, 1), "handed": np.array(handed, float)[:, None].repeat(4, 1),
            "recording": np.array(recording or [f"r{i}" for i in range(len(class_id))])}


# three pedestrians: clean (the filter wins), noisy (the model wins), short (the filter wins);
# one car where the model always wins
SPLIT = rows([PED, PED, PED, CAR], [0.02, 0.15, 0.3, 0.02], [False, False, True, False],
             top=[1.0, 1.0, 2.0, 1.0], handed=[0.5, 2.0, 1.0, 3.0])


def test_objective_is_the_class_mean_with_the_handed_off_agents_replaced():
    assert objective(SPLIT, PED, False, 0.0) == pytest.approx((1.0 + 1.0 + 2.0) / 3)
    assert objective(SPLIT, PED, False, 0.03) == pytest.approx((0.5 + 1.0 + 2.0) / 3)
    assert objective(SPLIT, PED, True, 0.03) == pytest.approx((0.5 + 1.0 + 1.0) / 3)
    assert objective(SPLIT, PED, False, math.inf) == pytest.approx((0.5 + 2.0 + 1.0) / 3)
    assert math.isnan(objective(SPLIT, AGENT_CLASSES.index("bus"), False, 0.0))


def test_fit_takes_the_best_pair_per_class():
    handoff, table = fit({"a": SPLIT}, grid=(0.0, 0.03, math.inf), require_interval=False)
    assert handoff.below_m[PED] == 0.03 and handoff.short_tracks[PED]
    assert handoff.below_m[CAR] == 0.0 and not handoff.short_tracks[CAR]
    assert table["pedestrian"]["short"] is True


def test_score_reports_both_and_counts_the_handed_off():
    handoff, _ = fit({"a": SPLIT}, grid=(0.0, 0.03, math.inf), require_interval=False)
    got = score(SPLIT, handoff)
    assert got["pedestrian"]["handed_off"] == 2
    assert got["pedestrian"]["with"][0] == pytest.approx(2.5 / 3, abs=1e-4)
    assert got["all"]["without"][0] == pytest.approx(5.0 / 4)


def test_a_gain_inside_the_noise_is_not_kept():
    """Four recordings of one pedestrian each: the filter wins by 0.5 m on all four (kept), or on
    two and loses by 0.4 m on the other two (a mean gain, but an interval across zero: dropped)."""
    rec = ["a", "b", "c", "d"]
    steady = rows([PED] * 4, [0.02] * 4, [False] * 4, top=[1.0] * 4, handed=[0.5, 0.5, 0.6, 0.4], recording=rec)
    mixed = rows([PED] * 4, [0.02] * 4, [False] * 4, top=[1.0] * 4, handed=[0.3, 0.3, 1.4, 1.4], recording=rec)
    kept, table = fit({"s": steady}, grid=(0.0, 0.03))
    assert kept.below_m[PED] == 0.03 and table["pedestrian"]["kept"]
    assert table["pedestrian"]["gain"]["ci_high"] < 0
    dropped, table = fit({"m": mixed}, grid=(0.0, 0.03))
    assert dropped.below_m[PED] == 0.0 and not table["pedestrian"]["kept"]
    assert table["pedestrian"]["best_m"] == 0.03 and table["pedestrian"]["gain"]["difference"] < 0



def path_rows(top_end, filter_end, truth_end, recording):
    """Straight paths along x ending at the given x (m) at 4 s, one agent per row, all cyclists."""
    n = len(top_end)
    frac = (np.arange(1, 11) / 10.0)[None, :, None]
    along = lambda ends: np.concatenate([np.asarray(ends, float)[:, None, None] * frac,  # noqa: E731
                                         np.zeros((n, 10, 1))], axis=-1)
    return {"class_id": np.full(n, CYC), "meas_std_m": np.full(n, 0.2), "short": np.zeros(n, bool),
            "recording": np.array(recording), "top_path": along(top_end), "filter_path": along(filter_end),
            "truth": along(truth_end), "dt_s": 0.4}


def test_toward_filter_takes_the_fraction_that_lands_on_the_truth():
    """Top mode ends at 10 m, filter at 6 m, truth at 7.9-8.2 m on four recordings: halfway is best
    (exact for the truth at 8 m)."""
    rows4 = path_rows([10.0] * 4, [6.0] * 4, [8.0, 7.9, 8.1, 8.2], ["a", "b", "c", "d"])
    base = Handoff.from_classes({})
    moved, table = fit_toward_filter({"s": rows4}, base, grid=(0.0, 0.25, 0.5, 0.75, 1.0))
    assert moved.toward_filter[CYC] == 0.5 and table["cyclist"]["kept"]
    np.testing.assert_allclose(moved_fde(rows4, moved, CYC, 0.5)[0], 0.0, atol=1e-9)
    np.testing.assert_allclose(moved_fde(rows4, base, CYC, 0.0)[:, -1], [2.0, 2.1, 1.9, 1.8])
    # w = 0 on the first recording: FDE 0.5 / 1.0 / 1.5 / 2.0 at 1-4 s (x = 10 m x t / 4 s against 8 m x t / 4 s)
    np.testing.assert_allclose(moved_fde(rows4, base, CYC, 0.0)[0], [0.5, 1.0, 1.5, 2.0])


def test_toward_filter_inside_the_noise_is_not_kept():
    """Halfway helps two recordings by 2 m and hurts two by more: the mean favours 0.5 at most in
    part, and an interval across zero keeps 0."""
    rows4 = path_rows([10.0] * 4, [6.0] * 4, [8.0, 8.0, 10.5, 10.5], ["a", "b", "c", "d"])
    moved, table = fit_toward_filter({"s": rows4}, Handoff.from_classes({}), grid=(0.0, 0.5))
    assert moved.toward_filter[CYC] == 0.0 and not table["cyclist"]["kept"]


@pytest.fixture(scope="module")
def tiny(tmp_path_factory):
    """Two copies of one tiny recording and two tiny checkpoints: one with a Kalman prior (the
    handoff can run) and the plain ``TINY`` one (it cannot)."""
    import dataclasses

    import torch
    from tiny_checkpoint import TINY, tiny_splits_and_checkpoint

    from crossmodal_ros.core.model_inputs import InputsConfig
    from crossmodal_ros.inference.checkpoint import make_checkpoint, save_checkpoint
    from crossmodal_ros.networks.registry import build_model, resolve_model_config

    root = tmp_path_factory.mktemp("handoff")
    plain = tiny_splits_and_checkpoint(root, "val_a", "val_b", 8_000_130)
    cfg = dataclasses.replace(TINY, prior="kalman_cv")
    torch.manual_seed(0)
    inputs = InputsConfig()
    kalman = save_checkpoint(root / "k.pt", make_checkpoint(build_model(cfg, inputs), resolve_model_config(cfg, inputs),
                                                           inputs))
    return root, plain, kalman


def test_the_command_writes_its_report_and_a_checkpoint_carrying_the_fit(tiny):
    import json

    from crossmodal_ros.core.handoff import handoff_from_checkpoint
    from crossmodal_ros.inference.checkpoint import load_checkpoint
    from crossmodal_ros.tools import fit_handoff

    root, _, kalman = tiny
    rc = fit_handoff.main(["--checkpoint", str(kalman), "--data", str(root / "val_a"), str(root / "val_b"),
                           "--out", str(root / "fit"), "--write", str(root / "k_h.pt")])
    assert rc == 0
    report = json.loads((root / "fit.json").read_text())
    assert set(report["objective"]) == {"car", "truck", "bus", "pedestrian", "cyclist"}
    assert "cross" in report and (root / "fit.png").is_file() and (root / "fit.md").is_file()
    written = load_checkpoint(root / "k_h.pt")
    assert "val_a" in written["handoff"]["fitted_on"]
    np.testing.assert_array_equal(handoff_from_checkpoint(written).below_m,
                                  [report["thresholds_m"][n] for n in AGENT_CLASSES])
    np.testing.assert_array_equal(handoff_from_checkpoint(written).toward_filter,
                                  [report["toward_filter"][n] for n in AGENT_CLASSES])
    assert "Top mode moved toward the filter's path" in (root / "fit.md").read_text()


def test_the_command_refuses_a_model_that_cannot_carry_a_handoff(tiny):
    from crossmodal_ros.tools import fit_handoff

    root, plain, _ = tiny
    with pytest.raises(SystemExit, match="mode scorer and a Kalman prior"):
        fit_handoff.main(["--checkpoint", str(plain), "--data", str(root / "val_a"), "--out", str(root / "x")])
