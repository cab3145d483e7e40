"""crossmodal-compare: a known paired difference is recovered with a recording-level interval."""

import json

import numpy as np
import pytest

from crossmodal_ros.tools.compare import compare, main, paired_difference


def write_eval(path, errors_by_method, recording, stamps, tracks, classes):
    arrays = {"bev/recording": np.asarray(recording).astype(str), "bev/stamp_ns": np.asarray(stamps),
              "bev/track_id": np.asarray(tracks), "bev/class_id": np.asarray(classes)}
    for method, fde in errors_by_method.items():
        arrays[f"bev/{method}/N=1/minFDE"] = np.repeat(np.asarray(fde)[:, None], 4, axis=1)
    np.savez(path.with_suffix(".npz"), **arrays)
    path.write_text(json.dumps({m: {} for m in errors_by_method}))
    return path


def synthetic(seed=0, recordings=30, per=20, shift=0.3):
    rng = np.random.default_rng(seed)
    rec = np.repeat([f"r{i}" for i in range(recordings)], per)
    level = np.repeat(rng.normal(0, 1.0, recordings), per)  # recording-level difficulty (shared)
    b = 3.0 + level + rng.normal(0, 0.5, rec.size)
    a = b + shift + np.repeat(rng.normal(0, 0.2, recordings), per) + rng.normal(0, 0.1, rec.size)
    return a, b, rec


def test_a_known_difference_is_recovered_inside_the_interval():
    a, b, rec = synthetic()
    r = paired_difference(a, b, rec, resamples=2000)
    assert r["ci_low"] < 0.3 < r["ci_high"]
    assert abs(r["difference"] - 0.3) < 0.1 and r["ci_high"] - r["ci_low"] < 0.4
    assert r["recordings"] == 30 and r["agents"] == 600


def test_resampling_whole_recordings_widens_the_interval_over_agents():
    a, b, rec = synthetic()
    by_recording = paired_difference(a, b, rec, resamples=2000)
    by_agent = paired_difference(a, b, np.arange(len(a)).astype(str), resamples=2000)
    assert (by_recording["ci_high"] - by_recording["ci_low"]) > 1.5 * (by_agent["ci_high"] - by_agent["ci_low"])


def test_cli_pairs_rows_across_two_files_by_recording_stamp_and_track(tmp_path, capsys):
    a, b, rec = synthetic(shift=-0.5)
    n = len(a)
    stamps, tracks = np.arange(n) * 10, np.arange(n) % 7
    classes = np.where(np.arange(n) % 2, 3, 0)  # pedestrians and cars
    order = np.random.default_rng(1).permutation(n)  # B's rows in another order, one row missing
    fa = write_eval(tmp_path / "a.json", {"model": a}, rec, stamps, tracks, classes)
    fb = write_eval(tmp_path / "b.json", {"model": b[order][1:]}, rec[order][1:], stamps[order][1:], tracks[order][1:],
                    classes[order][1:])
    out = tmp_path / "cmp.json"
    assert main([str(fa), str(fb), "--by", "class", "--resamples", "999", "--json", str(out)]) == 0
    res = json.loads(out.read_text())
    assert res["paired_agents"] == n - 1 and res["unpaired"] == {"a": 1, "b": 0}
    assert res["groups"]["all"]["ci_low"] < -0.5 < res["groups"]["all"]["ci_high"]
    assert set(res["groups"]) == {"all", "car", "pedestrian"}
    assert "| all |" in capsys.readouterr().out


def test_two_methods_of_one_file(tmp_path):
    a, b, rec = synthetic(shift=1.0)
    f = write_eval(tmp_path / "e.json", {"model": a, "constant_velocity": b}, rec, np.arange(len(a)), np.zeros(len(a), int),
                   np.zeros(len(a), int))
    r = compare(str(f), str(f), "model", "constant_velocity", "minFDE", "4s", "N=1", "N=1", resamples=999)
    assert r["groups"]["all"]["ci_low"] > 0.5


def test_groups_by_jitter_bin_split_the_paired_agents(tmp_path):
    a, b, rec = synthetic(shift=0.2)
    n = len(a)
    stamps, tracks = np.arange(n) * 10, np.zeros(n, int)
    f = write_eval(tmp_path / "e.json", {"model": a, "constant_velocity": b}, rec, stamps, tracks, np.zeros(n, int))
    keys = [f"{r}|{int(s)}|0" for r, s in zip(rec, stamps)]
    jitter = {k: (0.01 if i % 3 else 0.4) for i, k in enumerate(keys)}  # a third noisy
    res = compare(str(f), str(f), "model", "constant_velocity", "minFDE", "4s", "N=1", "N=1", resamples=999,
                  jitter=jitter)
    clean, noisy = res["groups"]["jitter [0, 0.05) m"], res["groups"]["jitter >= 0.35 m"]
    assert clean["agents"] + noisy["agents"] == n and noisy["agents"] == (n + 2) // 3
    assert set(res["groups"]) == {"all", "jitter [0, 0.05) m", "jitter >= 0.35 m"}


def test_one_log_gets_an_interval_over_its_tracks(tmp_path):
    """A real log is one recording: no recording-level interval, but one over its tracks, and the
    table counts tracks."""
    rng = np.random.default_rng(3)
    tracks = np.repeat(np.arange(40), 15)
    b = 3.0 + np.repeat(rng.normal(0, 1.0, 40), 15) + rng.normal(0, 0.3, tracks.size)
    a = b - 0.4 + np.repeat(rng.normal(0, 0.2, 40), 15)
    rec, stamps = np.full(tracks.size, "log"), np.tile(np.arange(15), 40)
    f = write_eval(tmp_path / "e.json", {"model": a, "constant_velocity": b}, rec, stamps, tracks,
                   np.zeros(tracks.size, int))
    by_rec = compare(str(f), str(f), "model", "constant_velocity", "minFDE", "4s", "N=1", "N=1", resamples=999)
    assert by_rec["groups"]["all"]["ci_low"] is None
    by_track = compare(str(f), str(f), "model", "constant_velocity", "minFDE", "4s", "N=1", "N=1", resamples=999,
                       unit="track")
    r = by_track["groups"]["all"]
    assert r["recordings"] == 40 and r["ci_low"] < -0.4 < r["ci_high"] < 0
    out = tmp_path / "cmp.md"
    assert main([str(f), str(f), "--unit", "track", "--resamples", "999", "--markdown", str(out)]) == 0
    assert "| tracks |" in out.read_text() and "bootstrap over tracks" in out.read_text()


def test_final_horizon_is_the_last_stored_one(tmp_path):
    """``--horizon final``: the last column of 2-D errors; 1-D errors (ETH/UCY's one horizon) as they are."""
    rec = np.repeat(["r0", "r1", "r2"], 4)
    n = rec.size
    a = tmp_path / "a.json"
    write_eval(a, {"model": np.ones(n), "base": np.zeros(n)}, rec, np.arange(n), np.zeros(n, int), np.zeros(n, int))
    arrays = dict(np.load(a.with_suffix(".npz")))
    arrays["bev/model/N=1/minFDE"][:, -1] = 5.0  # only the last horizon differs
    np.savez(a.with_suffix(".npz"), **arrays)
    assert compare(str(a), str(a), "model", "base", "minFDE", "final", "N=1", "N=1")["groups"]["all"]["difference"] == 5.0
    assert compare(str(a), str(a), "model", "base", "minFDE", "1s", "N=1", "N=1")["groups"]["all"]["difference"] == 1.0
    arrays = {k: (v[:, -1] if v.ndim == 2 else v) for k, v in arrays.items()}
    np.savez(a.with_suffix(".npz"), **arrays)
    assert compare(str(a), str(a), "model", "base", "minFDE", "final", "N=1", "N=1")["groups"]["all"]["difference"] == 5.0


def test_a_comma_joined_list_of_files_is_read_as_one_evaluation(tmp_path):
    a, b, rec = synthetic(shift=0.4)
    n = len(a)
    stamps, tracks, classes = np.arange(n), np.zeros(n, int), np.zeros(n, int)
    whole = write_eval(tmp_path / "whole.json", {"model": a, "constant_velocity": b}, rec, stamps, tracks, classes)
    half = n // 2  # one file per half of the recordings, as one replay per recording
    parts = [write_eval(tmp_path / f"part{i}.json", {"model": a[s], "constant_velocity": b[s]}, rec[s], stamps[s],
                        tracks[s], classes[s]) for i, s in enumerate((slice(0, half), slice(half, n)))]
    joined = ",".join(str(p) for p in parts)
    one = compare(str(whole), str(whole), "model", "constant_velocity", "minFDE", "4s", "N=1", "N=1", resamples=999)
    two = compare(joined, joined, "model", "constant_velocity", "minFDE", "4s", "N=1", "N=1", resamples=999)
    assert two["paired_agents"] == n
    assert two["groups"]["all"] == one["groups"]["all"]


def test_view_b_pairs_the_rows_of_another_view(tmp_path):
    n = 40
    rec, stamps, tracks, classes = np.repeat(["r0", "r1"], n // 2), np.arange(n), np.zeros(n, int), np.zeros(n, int)
    fa = write_eval(tmp_path / "a.json", {"model": np.full(n, 2.0)}, rec, stamps, tracks, classes)
    fb = write_eval(tmp_path / "b.json", {"model": np.full(n, 3.0)}, rec, stamps, tracks, classes)
    with np.load(fb.with_suffix(".npz")) as data:  # B's rows under the view "rgb"
        np.savez(fb.with_suffix(".npz"), **{k.replace("bev/", "rgb/", 1): data[k] for k in data.files})
    r = compare(str(fa), str(fb), "model", "model", "minFDE", "4s", "N=1", "N=1", resamples=999, view_b="rgb")
    assert r["view_b"] == "rgb" and r["paired_agents"] == n
    assert r["groups"]["all"]["difference"] == pytest.approx(-1.0)
