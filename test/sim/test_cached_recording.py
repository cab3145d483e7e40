import json

from crossmodal_ros.sim import cached_recording as cr


def fake_generate(calls):
    def generate(out, seed, duration_s):
        calls.append((out.name, seed, duration_s))
        (out / "bag").mkdir(parents=True)
        (out / "bag" / "metadata.yaml").write_text("x")
        (out / "scenario.json").write_text(json.dumps({"version": cr.SIM_VERSION, "seed": seed}))
    return generate


def test_a_missing_recording_is_generated_then_reused(tmp_path, monkeypatch):
    calls = []
    monkeypatch.setattr(cr, "generate_recording", fake_generate(calls))
    first = cr.cached_recording(tmp_path, 7, 30.0)
    second = cr.cached_recording(tmp_path, 7, 30.0)
    assert first == second == (tmp_path / "demo_seed7_30s", tmp_path / "demo_seed7_30s" / "bag")
    assert calls == [("demo_seed7_30s", 7, 30.0)]


def test_an_interrupted_or_outdated_recording_is_generated_again(tmp_path, monkeypatch):
    calls = []
    monkeypatch.setattr(cr, "generate_recording", fake_generate(calls))
    partial = tmp_path / "demo_seed9000007_30s"
    (partial / "bag").mkdir(parents=True)  # no scenario.json: the run was interrupted
    cr.cached_recording(tmp_path, 9_000_007, 30.0)
    (partial / "scenario.json").write_text(json.dumps({"version": "0.old"}))
    cr.cached_recording(tmp_path, 9_000_007, 30.0)
    assert calls == [("demo_seed9000007_30s", 9_000_007, 30.0)] * 2
