"""The demo's printed summary: every method's most probable mode beside its six modes."""

from crossmodal_ros.ros.demo import print_summary


def cell(fde_4s):
    return {"minADE": {"4s": fde_4s / 2}, "minFDE": {"4s": fde_4s}, "MR": {"4s": 0.5}, "count": 7}


def test_the_summary_prints_the_most_probable_mode_and_the_six_modes(capsys):
    summary = {"model": "m", "backends": {}, "cycles": 3, "silent_cycles": 0, "branch_timeline": [[0.0, "rgb"]],
               "failover_delay_s": None, "latency_ms": {"p50_ms": 1.0, "p99_ms": 2.0, "max_ms": 3.0},
               "metrics": {"m": {"N=1": {"rgb": cell(5.41)}, "K=6": {"rgb": cell(3.85)},
                                 "served": {"rgb": {"rgb: m:frontal": 3}}}}}
    print_summary(summary, {})
    line = next(s for s in capsys.readouterr().out.splitlines() if " on " in s and "rgb" in s)
    assert "most probable FDE@4s 5.41 m" in line and "minFDE_6@4s 3.85 m" in line
