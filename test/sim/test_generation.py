"""Generated datasets: byte-identical to extracting the same seed's bag, resumable, with
sidecars; the sensor frames a generator renders are the ones windows use."""

from __future__ import annotations

import json
import zipfile

import pytest

from crossmodal_ros.core.model_inputs import InputsConfig
from crossmodal_ros.data.dataset import TrajectoryDataset, extract_bag
from crossmodal_ros.sim.generation import GenerationConfig, generate_recording_samples, generate_split, sensor_frames
from crossmodal_ros.sim.recording import SIM_VERSION, Scenario, generate_recording

SEED, DURATION_S, AGENTS = 7, 8.0, 12


def _sample_members(root, part_name):
    """[(stamp, {field: stored .npy bytes})] of every sample of one part file."""
    part = json.loads((root / "parts" / f"{part_name}.json").read_text())
    out = []
    for entry in part["samples"]:
        with zipfile.ZipFile(root / "shards" / entry["shard"]) as zf:
            members = {n.split("/", 1)[1]: zf.read(n) for n in zf.namelist() if n.startswith(entry["key"] + "/")}
        out.append((entry["stamp_ns"], members))
    return out


@pytest.fixture(scope="module")
def bag_and_generated(tmp_path_factory):
    root = tmp_path_factory.mktemp("gen")
    rec = generate_recording(root / "rec", seed=SEED, duration_s=DURATION_S, num_agents=AGENTS)
    extract_bag(rec.bag_path, root / "from_bag")
    res = generate_recording_samples(SEED, root / "generated", GenerationConfig(duration_s=DURATION_S, num_agents=AGENTS))
    return root, rec, res


def test_generated_samples_are_byte_identical_to_bag_extraction(bag_and_generated):
    root, _, res = bag_and_generated
    from_bag = _sample_members(root / "from_bag", "rec_bag")
    generated = _sample_members(root / "generated", f"seed{SEED}")
    assert len(from_bag) == len(generated) == res["samples_written"] > 0
    for (stamp_a, a), (stamp_b, b) in zip(from_bag, generated):
        assert stamp_a == stamp_b
        assert sorted(a) == sorted(b)
        for field in a:
            assert a[field] == b[field], (stamp_a, field)


def test_generator_renders_only_window_frames(bag_and_generated):
    root, _, res = bag_and_generated
    part = json.loads((root / "generated" / "parts" / f"seed{SEED}.json").read_text())
    rec = part["recording"]
    # one sensor frame per window (every 4th frame from 0 s), not all 80
    assert rec["frames"] == 80
    assert rec["rendered_frames"] == res["windows_considered"]


def test_sensor_frames_are_first_observed_steps():
    sc = Scenario(SEED, num_agents=AGENTS, camera=False)
    frames = []
    for _ in range(30):
        frames.append(sc.observe())
        sc.advance()
    # windows at 1.6 s, 2.0 s, 2.4 s (stride 0.4 s) use the sweeps 1.6 s earlier
    assert sensor_frames(frames, InputsConfig(), 0.4) == {0, 4, 8, 12}


def test_sidecars_match_the_bag_recordings(bag_and_generated):
    root, rec, _ = bag_and_generated
    gen_dir = root / "generated" / "recordings" / f"seed{SEED}"
    for name in ("ground_truth.npz", "extrinsics.yaml", "lane_graph.json"):
        assert (gen_dir / name).read_bytes() == (rec.out_dir / name).read_bytes(), name
    assert not (gen_dir / "bag").exists()


def test_split_resumes_and_reads_back(tmp_path):
    # a tuple setting reads back from dataset.json as a list: resuming must still match
    gen = GenerationConfig(duration_s=6.4, num_agents=6, camera=False, tracker_noise_scale=(0.1, 1.0))
    seeds = [8_000_100, 8_000_101]  # outside every corpus seed range
    generate_split("val", seeds[:1], tmp_path, gen, workers=1, progress=False)
    first = (tmp_path / "parts" / f"seed{seeds[0]}.json").stat().st_mtime_ns
    desc = generate_split("val", seeds, tmp_path, gen, workers=1, progress=False)
    assert (tmp_path / "parts" / f"seed{seeds[0]}.json").stat().st_mtime_ns == first  # skipped, not redone
    assert desc["generation"]["seeds"] == seeds and desc["generation"]["sim_version"] == SIM_VERSION
    assert desc["totals"]["bags"] == 2
    ds = TrajectoryDataset(tmp_path)
    assert len(ds) == desc["totals"]["samples"] > 0
    assert ds[0]["bev_past_m"].shape[1:] == (5, 2)


def test_resume_with_other_settings_is_refused(tmp_path):
    gen = GenerationConfig(duration_s=6.4, num_agents=6, camera=False)
    generate_split("val", [8_000_102], tmp_path, gen, workers=1, progress=False)
    with pytest.raises(ValueError, match="config"):
        generate_split("val", [8_000_102], tmp_path, GenerationConfig(duration_s=8.0, num_agents=6, camera=False),
                       workers=1, progress=False)


def test_a_split_from_before_a_new_setting_resumes(tmp_path):
    """corpora v2-v4 were written before ``parked_agents`` / ``kerb_parking`` existed: a missing
    setting reads as its default, which generates as before."""
    gen = GenerationConfig(duration_s=6.4, num_agents=6, camera=False)
    generate_split("val", [8_000_104], tmp_path, gen, workers=1, progress=False)
    desc_path = tmp_path / "dataset.json"
    desc = json.loads(desc_path.read_text())
    for key in ("parked_agents", "kerb_parking"):
        del desc["generation"]["config"][key]
    desc_path.write_text(json.dumps(desc))
    out = generate_split("val", [8_000_104, 8_000_105], tmp_path, gen, workers=1, progress=False)
    assert out["totals"]["bags"] == 2
    with pytest.raises(ValueError, match="config"):  # but not when the split was made with it on
        generate_split("val", [8_000_104], tmp_path, GenerationConfig(duration_s=6.4, num_agents=6, camera=False,
                                                                      kerb_parking=True), workers=1, progress=False)


def test_cli_generate_records_the_tracker_noise_scale(tmp_path):
    import json

    from crossmodal_ros.tools.dataset import main

    out = tmp_path / "v3"
    assert main(["generate", "--split", "val", "--recordings", "1", "--duration-s", "4.8", "--agents", "4",
                 "--workers", "1", "--seed-base", "8000103", "--modalities", "bev", "--no-progress",
                 "--tracker-noise-scale", "0.1", "0.5", "--out", str(out)]) == 0
    generation = json.loads((out / "dataset.json").read_text())["generation"]
    assert generation["config"]["tracker_noise_scale"] == [0.1, 0.5]
