"""``crossmodal-bench`` smoke tests: tiny settings, the JSON layout of issue 7."""

import json
import subprocess
import sys

import numpy as np
import pytest

from crossmodal_ros.core.input_kinds import DEFAULT_TOPICS
from crossmodal_ros.offline import workloads
from crossmodal_ros.tools import bench


@pytest.mark.slow  # 20-120 s: the whole CLI in a subprocess; the unit tests below cover its parts
def test_bench_quick_writes_layout(tiny_bag, tmp_path):
    out = tmp_path / "bench.json"
    # in a subprocess: torch/matplotlib global state must not leak into later tests of the session
    proc = subprocess.run([sys.executable, "-m", "crossmodal_ros.tools.bench", "--json", str(out), "--quick",
                           "--bag", str(tiny_bag), "--agents", "1", "4", "--samples", "1", "2", "--cycles", "3",
                           "--warmup", "12", "--seconds", "2.5"], capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stderr[-2000:]
    r = json.loads(out.read_text())
    assert set(r["cycle"]) == set(bench.VARIANTS)
    for variant, by_k in r["cycle"].items():
        assert set(by_k) == {"1", "4"}
        for k, by_n in by_k.items():
            assert set(by_n) == {"N=1", "N=2"}
            for cell in by_n.values():
                assert cell["n"] == 3 and 0 < cell["p50_ms"] <= cell["p99_ms"] <= cell["max_ms"]
                assert {"decode", "window", "network", "markers"} <= set(cell["stages"])
                assert cell["agents_mean"] == int(k)
    assert r["cycle"]["lidar"]["4"]["N=2"]["branches"] == {"lidar": 3}
    assert "bev_static" in r["cycle"]["lidar"]["4"]["N=2"]["stages"]
    assert r["cycle"]["rgb"]["4"]["N=2"]["branches"] == {"rgb": 3}
    assert "frontal_flow" in r["cycle"]["rgb"]["4"]["N=2"]["stages"]
    fusion = r["cycle"]["fusion"]["4"]["N=2"]["stages"]
    assert "bev_static" in fusion and "frontal_flow" in fusion  # fusion needs both views
    assert r["machine"]["cpus"] >= 1 and len(r["machine"]["load_avg"]) == 3
    for when in ("machine", "machine_end"):  # the speed reference that dates the figures
        assert r[when]["speed"]["python_loop_ms"] > 0 and r[when]["speed"]["matmul_gflops"] > 0
        assert 0.2 < r[when]["speed"]["two_thread_scaling"] < 3.0  # in order / beside each other: about 1-2
    assert out.with_suffix(".md").read_text().startswith("# crossmodal-bench")
    assert out.with_suffix(".png").stat().st_size > 0


def test_replicated_tracks_and_dense_clouds(tiny_bag):
    msgs = bench.load_messages(tiny_bag, 0.5)
    tracks = next(m for t, m in msgs if t == DEFAULT_TOPICS["tracks"] and m.markers)
    rep = workloads.replicate_tracks(tracks, 50)
    ids = [m.id for m in rep.markers]
    assert len(ids) == 50 and len(set(ids)) == 50
    cloud = next(m for t, m in msgs if t == DEFAULT_TOPICS["lidar"])
    dense = workloads.densify_cloud(cloud, 3 * cloud.width + 7)
    assert dense.width == 3 * cloud.width + 7 and len(dense.data) == dense.width * dense.point_step
    xyz = np.asarray(dense.data).reshape(dense.width, dense.point_step)[:, :12].copy().view(np.float32)
    assert np.isfinite(xyz).all()


@pytest.mark.slow
@pytest.mark.dds
def test_bench_dds_part(tiny_bag, tmp_path):
    out = tmp_path / "bench.json"
    proc = subprocess.run([sys.executable, "-m", "crossmodal_ros.tools.bench", "--json", str(out), "--bag",
                           str(tiny_bag), "--skip", "cycle", "train", "--dds-agents", "8", "--dds-seconds", "4",
                           "--rss-minutes", "0.5", "--rss-rate", "2"], capture_output=True, text=True, timeout=280)
    assert proc.returncode == 0, proc.stderr[-2000:]
    r = json.loads(out.read_text())
    assert {"p50_ms", "p99_ms", "dropped", "overruns"} <= set(r["dds"])
    assert r["dds"]["markers_received"] > 0
    assert "rss_growth_pct" in r


def fake_batch(past_steps: int, future_valid: bool, windows: int = 2):
    import torch

    return {"past_valid": torch.ones(windows, past_steps), "future_valid": torch.full((windows, 3), future_valid),
            "agent_mask": torch.ones(windows, 3, dtype=torch.bool), "name": "not a tensor"}


@pytest.mark.timeout(20)
def test_training_steps_stop_when_every_batch_is_skipped():
    calls = []
    loader = [fake_batch(0, True), fake_batch(5, False)]  # no past steps / no valid future
    assert bench.timed_training_steps(loader, calls.append, steps=3) is None
    assert calls == []


def test_training_steps_pass_over_the_loader_again_and_time_only_the_measured_steps():
    calls = []
    loader = [fake_batch(5, True, windows=2), fake_batch(0, True)]
    windows, agents, wall_s, cpu_s = bench.timed_training_steps(loader, calls.append, steps=3, warmup=2)
    assert len(calls) == 5 and all(set(b) == {"past_valid", "future_valid", "agent_mask"} for b in calls)
    assert (windows, agents) == (3 * 2, 3 * 6) and wall_s >= 0 and cpu_s >= 0


def test_zero_train_steps_is_an_error_not_a_crash(tmp_path, capsys):
    assert bench.main(["--json", str(tmp_path / "b.json"), "--skip", "cycle", "dds", "rss",
                       "--train-steps", "0", "--bag", str(tmp_path)]) == 2
    assert "--train-steps must be >= 1" in capsys.readouterr().err


def test_without_bag_the_benchmark_recording_is_generated_or_reused(tmp_path, monkeypatch):
    calls = []
    monkeypatch.setattr(bench, "cached_recording", lambda cache, seed, duration_s: calls.append(
        (cache, seed, duration_s)) or (tmp_path / "rec", tmp_path / "rec" / "bag"))
    assert bench.main(["--json", str(tmp_path / "b.json"), "--skip", "cycle", "dds", "rss", "train"]) == 0
    assert calls == [(bench.REPO / ".cache", 7, 30.0)]
    assert json.loads((tmp_path / "b.json").read_text())["settings"]["bag"] == str(tmp_path / "rec" / "bag")
