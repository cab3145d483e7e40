"""``crossmodal-bench`` smoke tests: tiny settings, the JSON layout of issue 7."""

import json
import subprocess
import sys

import numpy as np
import pytest

from crossmodal_ros.core.input_kinds import DEFAULT_TOPICS
from crossmodal_ros.offline import workloads
from crossmodal_ros.tools import bench


def test_bench_quick_writes_layout(tiny_bag, tmp_path):
    out = tmp_path / "bench.json"
    # in a subprocess: torch/matplotlib global state must not leak into later tests of the session
    proc = subprocess.run([sys.executable, "-m", "crossmodal_ros.tools.bench", "--json", str(out), "--quick",
                           "--bag", str(tiny_bag), "--agents", "1", "4", "--samples", "1", "2", "--cycles", "3",
                           "--warmup", "6", "--seconds", "2.5"], capture_output=True, text=True, timeout=120)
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
