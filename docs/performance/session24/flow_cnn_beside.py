"""Session 24: the flow CNN (CNN_3D) on the helper thread beside the static CNN, against session 23's
pairing (the whole map encoder on the cycle thread, the neighbour encoder alone on the helper).

Whole cycles of the shipped model at 32 agents, N = 20, taking turns cycle by cycle in one process
(``alternate_cycles.alternate``). Session 23's arm runs that session's ``ModalityBranch.condition``
(from git, 8adf574) with the map encoder traced whole, as session 23 traced it. Both arms' predictions
are compared on one pass of each first.

The change was measured and not kept, so the package no longer has it: apply it first, from the
repository root, then run the script and take the change out again:
``git apply docs/performance/session24/flow_cnn_beside.patch && python docs/performance/session24/flow_cnn_beside.py 3;
git apply -R docs/performance/session24/flow_cnn_beside.patch``.
"""
import sys
import types
from pathlib import Path

import torch

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "session23"))
import alternate_cycles as ac

SESSION_23 = "8adf574"


def main() -> None:
    passes = ac.passes_argument()
    pred, inputs = ac.shipped_predictor()
    old_model = ac.session22_module("crossmodal_ros/networks/model.py", SESSION_23)
    branch = pred.model.branches["bev"]
    ext = branch.external
    recorded = {}
    hook = ext.register_forward_pre_hook(lambda module, args: recorded.setdefault("args", args))
    messages = ac.bench_messages()
    ac.alternate(pred, inputs, messages[:400], ["warm"], lambda mode: setattr(branch, "condition",
                 types.MethodType(old_model.ModalityBranch.condition, branch)), passes=1)
    hook.remove()
    with torch.inference_mode():
        ext_whole = torch.jit.trace(ext.eval(), recorded["args"], check_trace=False)
    old_condition = types.MethodType(old_model.ModalityBranch.condition, branch)

    def use_mode(mode: str) -> None:
        if mode == "session 23":
            branch.external, branch.condition = ext_whole, old_condition
        else:
            branch.external = ext
            branch.__dict__.pop("condition", None)

    arms = ["session 23", "session 24"]
    cycles, same = ac.same_predictions(pred, inputs, messages, arms, use_mode)
    print(f"predictions of {cycles} cycles identical in both arms: {same}")
    for mode, ms in ac.alternate(pred, inputs, messages, arms, use_mode, passes=passes).items():
        print(ac.summary(mode, ms))


if __name__ == "__main__":
    main()
