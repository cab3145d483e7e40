"""ETH/UCY loader, windows, dataset writing and the evaluation's metrics.

Hand-made files with exact expected values always run; slices of the real files come from
``$CROSSMODAL_DATA_DIR/eth_ucy`` (default ``<repo>/../shared/data``) and skip without them.
"""

import json
import os
from pathlib import Path

import numpy as np
import pytest

from crossmodal_ros.data import eth_ucy
from crossmodal_ros.tools import evaluate_eth_ucy as ev

DATA = Path(os.environ.get("CROSSMODAL_DATA_DIR", Path(__file__).resolve().parents[2].parent / "shared" / "data"))
ETH = DATA / "eth_ucy"
real = pytest.mark.skipif(not (ETH / "eth" / "val").is_dir(), reason=f"ETH/UCY data not found in {ETH}")


def write_file(path: Path, rows) -> Path:
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text("".join(f"{f:.1f}\t{p:.1f}\t{x}\t{y}\n" for f, p, x, y in rows) + "\n")
    return path


def tiny_rows():
    """Ped 1 walks +1 m/frame in x from (0, 0) over frames 0..50; ped 2 stands at (0, 3) at frames
    10..30 (not present in all frames of most windows); ped 3 only at frame 60 (after a gap)."""
    rows = [(10 * t, 1, float(t), 0.0) for t in range(6)]
    rows += [(10 * t, 2, 0.0, 3.0) for t in range(1, 4)]
    rows += [(70.0, 3, 5.0, 5.0)]
    return rows


def test_read_file_sorts_and_skips_blank_lines(tmp_path):
    f = write_file(tmp_path / "a.txt", list(reversed(tiny_rows())))
    data = eth_ucy.read_file(f)
    assert data.shape == (10, 4)
    assert np.all(np.diff(data[:, 0]) >= 0)
    assert data[0].tolist() == [0.0, 1.0, 0.0, 0.0]
    assert eth_ucy.frame_step(data[:, 0]) == 10.0


def test_windows_exact_values(tmp_path):
    data = eth_ucy.read_file(write_file(tmp_path / "a.txt", tiny_rows()))
    ws = eth_ucy.windows_from_table(data, obs=2, pred=2)
    # frames 0..50 give starts 0, 10, 20 (4 consecutive frames); the 50 -> 70 gap ends it
    assert [w.frame for w in ws] == [0.0, 10.0, 20.0]
    w = ws[1]  # frames 10, 20 | 30, 40
    assert w.ped_ids.tolist() == [1, 2]  # target first, then context
    assert w.targets.tolist() == [True, False]
    # origin = mean of the last observed positions of agents valid then: (2, 0) and (0, 3)
    np.testing.assert_allclose(w.origin, [1.0, 1.5])
    np.testing.assert_allclose(w.past[0], [[0.0, -1.5], [1.0, -1.5]])
    np.testing.assert_allclose(w.future[0], [[2.0, -1.5], [3.0, -1.5]])
    assert w.future_valid[1].tolist() == [True, False]  # ped 2 at frame 30, gone at 40
    np.testing.assert_allclose(w.future[1], [[-1.0, 1.5], [0.0, 0.0]])
    w0 = ws[0]  # frames 0, 10: ped 2 appears at the second observed frame -> leading step filled
    assert w0.past_valid[1].tolist() == [False, True]
    np.testing.assert_allclose(w0.past[1, 0], w0.past[1, 1])


def test_max_agents_keeps_targets_and_nearest(tmp_path):
    rows = [(10 * t, 1, float(t), 0.0) for t in range(4)]
    rows += [(0.0, 2, 0.5, 0.0), (0.0, 3, 50.0, 0.0), (0.0, 4, 1.5, 0.0)]
    data = eth_ucy.read_file(write_file(tmp_path / "b.txt", rows))
    (w,) = eth_ucy.windows_from_table(data, obs=2, pred=2, max_agents=2)
    assert w.ped_ids.tolist() == [1, 2]


def test_constant_velocity_and_metrics_exact(tmp_path):
    folder = tmp_path / "split"
    write_file(folder / "a.txt", tiny_rows())
    res = ev.evaluate_sets({"tiny": eth_ucy.folder_files(folder)}, None, 2, 2, [20])
    cell = res["constant_velocity"]["N=20"]["bev"]["tiny"]
    assert cell == {"minADE": {"0.8s": 0.0}, "minFDE": {"0.8s": 0.0}, "count": 3}
    assert res["constant_velocity"]["N=20"]["bev"]["average"]["minADE"]["0.8s"] == 0.0
    assert "social_gan (published)" not in res  # published rows are 8/12 only
    pred = np.zeros((1, 2, 3, 2))
    pred[0, 1, :, 0] = [1.0, 2.0, 3.0]
    gt = np.array([[[1.0, 0.0], [2.0, 0.0], [4.0, 0.0]]])
    a, f = ev.per_agent_errors(pred, gt)
    np.testing.assert_allclose(a, [1.0 / 3.0])
    np.testing.assert_allclose(f, [1.0])


def test_write_dataset_round_trip_and_rotation(tmp_path):
    from crossmodal_ros.data.dataset import TrajectoryDataset, collate_samples

    data = eth_ucy.read_file(write_file(tmp_path / "a.txt", tiny_rows()))
    ws = eth_ucy.windows_from_table(data, obs=2, pred=2)
    cfg = eth_ucy.inputs_config(2, 2)
    desc = eth_ucy.write_dataset(ws, tmp_path / "ds", cfg, augment_rotations=1)
    assert desc["totals"]["samples"] == 6
    ds = TrajectoryDataset(tmp_path / "ds")
    assert ds.inputs_config.observed_steps == 2 and ds.inputs_config.predicted_steps == 2
    s = ds[2]  # window 1, unrotated
    np.testing.assert_allclose(s["bev_past_m"], ws[1].past)
    assert s["class_ids"].tolist() == [3, 3]  # pedestrian
    assert s["neighbor_idx"].tolist() == [[1] + [-1] * 7, [0] + [-1] * 7]
    rot = ds[3]["bev_past_m"]  # rotated copy: distances preserved
    np.testing.assert_allclose(np.linalg.norm(rot[:, 1] - rot[:, 0], axis=-1),
                               np.linalg.norm(ws[1].past[:, 1] - ws[1].past[:, 0], axis=-1), atol=1e-5)
    batch = collate_samples([ds[0], ds[2]])
    assert batch["bev_future_m"].shape == (2, 2, 2, 2)
    r = eth_ucy.rotate_window(ws[1], np.pi / 2)
    np.testing.assert_allclose(r.past[0, 0], [1.5, 0.0], atol=1e-6)


def test_trajectory_only_model_on_windows_8_12(tmp_path):
    import torch

    from crossmodal_ros.networks.registry import build_model, resolve_model_config
    from crossmodal_ros.training.config import load_experiment_config

    torch.set_num_threads(1)
    rows = [(10 * t, p, float(t) * 0.4, float(p)) for t in range(20) for p in range(3)]
    data = eth_ucy.read_file(write_file(tmp_path / "c.txt", rows))
    ws = eth_ucy.windows_from_table(data, obs=8, pred=12)
    assert len(ws) == 1 and ws[0].targets.all()
    cfg = load_experiment_config(str(Path(__file__).resolve().parents[2] / "config/train/eth_ucy.yaml"), [])
    inputs = eth_ucy.inputs_config(8, 12)
    model = build_model(resolve_model_config(cfg.model, inputs), inputs).eval()
    pos, mask = model.predict(eth_ucy.batch_windows(ws, 8), "bev", 20, generator=torch.Generator().manual_seed(0))
    assert tuple(pos.shape) == (1, 3, 20, 12, 2) and bool(mask.all())


@real
def test_real_file_slice():
    f = ETH / "hotel" / "val" / "biwi_eth_val.txt"
    data = eth_ucy.read_file(f)
    assert data.shape[1] == 4 and data.shape[0] > 500
    assert eth_ucy.frame_step(data[:, 0]) == 10.0
    ws = eth_ucy.windows_from_table(data, 8, 12)
    assert len(ws) > 20
    assert all(w.targets[: w.targets.sum()].all() for w in ws)  # targets first
    step = np.linalg.norm(np.diff(ws[0].past[ws[0].targets], axis=1), axis=-1)
    assert 0.05 < float(np.median(step)) < 1.0  # walking speed: metres per 0.4 s


@real
def test_real_split_dir_cv_in_expected_range(tmp_path):
    out = tmp_path / "cv.json"
    ev.main(["--obs", "8", "--pred", "12", "--split-dir", str(ETH / "hotel" / "val"), "--json", str(out)])
    res = json.loads(out.read_text())
    cell = res["constant_velocity"]["N=20"]["bev"]["val"]
    assert 0.3 < cell["minADE"]["4.8s"] < 0.7 and 0.6 < cell["minFDE"]["4.8s"] < 1.5
    assert res["social_stgcnn (published)"]["N=20"]["bev"]["average"]["minADE"]["4.8s"] == 0.44


def _tiny_checkpoint(path: Path, zero: bool) -> Path:
    """An untrained 2/2 trajectory-only checkpoint; ``zero``: every weight 0, so the decoder's
    residual is 0 and the prediction is exactly the constant-velocity prior."""
    import torch

    from crossmodal_ros.inference.checkpoint import make_checkpoint, save_checkpoint
    from crossmodal_ros.networks.registry import build_model, resolve_model_config
    from crossmodal_ros.training.config import load_experiment_config

    torch.manual_seed(0)
    cfg = load_experiment_config(str(Path(__file__).resolve().parents[2] / "config/train/eth_ucy.yaml"), [])
    inputs = eth_ucy.inputs_config(2, 2)
    model_cfg = resolve_model_config(cfg.model, inputs)
    model = build_model(model_cfg, inputs)
    if zero:
        with torch.no_grad():
            for p in model.parameters():
                p.zero_()
    return save_checkpoint(path, make_checkpoint(model, model_cfg, inputs))


def test_scene_checkpoint_pattern_with_split_dirs(tmp_path):
    """``{scene}`` + ``--split-dir NAME=DIR``: each folder is scored by the checkpoint of its NAME."""
    folder = tmp_path / "held_out"
    write_file(folder / "a.txt", tiny_rows())  # ped 1 walks straight: constant velocity is exact
    _tiny_checkpoint(tmp_path / "m_cv.pt", zero=True)
    _tiny_checkpoint(tmp_path / "m_rand.pt", zero=False)
    out = tmp_path / "res.json"
    ev.main(["--checkpoint", str(tmp_path / "m_{scene}.pt"), "--split-dir", f"cv={folder}",
             "--split-dir", f"rand={folder}", "--samples", "1", "--json", str(out)])
    res = json.loads(out.read_text())
    model = res["trajectory_only"]["N=1"]["bev"]
    assert model["cv"]["minFDE"]["0.8s"] == 0.0  # zero weights -> the CV prior, exact here
    assert model["rand"]["minFDE"]["0.8s"] > 0.0  # its own (random) checkpoint, not m_cv.pt
    assert res["_meta"]["checkpoints"] == {"cv": str(tmp_path / "m_cv.pt"), "rand": str(tmp_path / "m_rand.pt")}


def test_scene_checkpoint_pattern_names_missing_fold(tmp_path):
    folder = tmp_path / "test"
    write_file(folder / "a.txt", tiny_rows())
    with pytest.raises(SystemExit, match="NAME=DIR"):
        ev.main(["--checkpoint", str(tmp_path / "m_{scene}.pt"), "--split-dir", str(folder),
                 "--json", str(tmp_path / "res.json")])


def test_heldout_files_are_the_scene_own_recordings_from_other_folds(tmp_path):
    """Fold univ's held-out scene = students001/003's ``_train`` and ``_val`` parts, found in another
    fold's folders; the fold's own folders (which never hold them) are not searched."""
    for fold in ("eth", "univ"):
        for part in ("train", "val"):
            for rec in ("students001", "students003", "biwi_hotel"):
                if fold == "univ" and rec.startswith("students"):
                    continue  # a fold never holds its own scene
                write_file(tmp_path / fold / part / f"{rec}_{part}.txt", tiny_rows())
    files = eth_ucy.heldout_files(tmp_path, "univ")
    assert [(f.parts[-3], f.name) for f in files] == [
        ("eth", "students001_train.txt"), ("eth", "students001_val.txt"),
        ("eth", "students003_train.txt"), ("eth", "students003_val.txt")]


def test_heldout_files_missing_part_names_it(tmp_path):
    write_file(tmp_path / "hotel" / "train" / "biwi_eth_train.txt", tiny_rows())
    with pytest.raises(FileNotFoundError, match="biwi_eth_val.txt"):
        eth_ucy.heldout_files(tmp_path, "eth")


@real
def test_real_heldout_scene_is_the_whole_recording():
    """eth's held-out scene: biwi_eth's two parts, 3666 + 1826 lines, none in fold eth's folders."""
    files = eth_ucy.heldout_files(ETH, "eth")
    assert [f.name for f in files] == ["biwi_eth_train.txt", "biwi_eth_val.txt"]
    assert [len(eth_ucy.read_file(f)) for f in files] == [3666, 1826]
    own = {f.name for part in ("train", "val") for f in (ETH / "eth" / part).glob("*.txt")}
    assert not own & {f.name for f in files}


def test_cli_split_heldout_scores_each_fold_on_its_own_scene(tmp_path):
    """``--split heldout``: scene eth is scored on biwi_eth's parts from another fold's folders."""
    for part in ("train", "val"):
        write_file(tmp_path / "hotel" / part / f"biwi_eth_{part}.txt", tiny_rows())
    out = tmp_path / "res.json"
    ev.main(["--data-root", str(tmp_path), "--split", "heldout", "--scenes", "eth", "--obs", "2", "--pred", "2",
             "--json", str(out)])
    res = json.loads(out.read_text())
    assert [Path(f).name for f in res["_meta"]["sets"]["eth"]] == ["biwi_eth_train.txt", "biwi_eth_val.txt"]
    assert res["constant_velocity"]["N=20"]["bev"]["eth"]["minFDE"]["0.8s"] == 0.0  # ped 1 walks straight
