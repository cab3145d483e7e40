"""Diagnosis only (session 16): `crossmodal-import av2-score` with one model input ablated by a monkeypatch.

    python ablate_av2.py noneigh|nostatic|nostatic_veh|nostatic_ped|nostatic_cyc|noenv av2-score DIR --checkpoint C --name N --json J
"""
import sys, torch
from crossmodal_ros.networks import model as M
what = sys.argv[1]
orig = M.ModalityBranch.condition
def condition(self, batch, frame=None):
    batch = dict(batch)
    past_key, static_key, flow_key, _ = M.MODALITY_KEYS[self.modality]
    if what == "noneigh":
        batch["neighbor_idx"] = torch.full_like(batch["neighbor_idx"], -1)
    if what.startswith("nostatic"):
        past = batch[past_key]
        disp = (past[..., -1, :] - past[..., 0, :]).norm(dim=-1)
        static = disp < 1.0
        only = {"nostatic_veh": (0, 1, 2), "nostatic_ped": (3,), "nostatic_cyc": (4,)}.get(what)
        if only is not None:  # only stationary neighbours of these classes (car 0 truck 1 bus 2 pedestrian 3 cyclist 4)
            cls = batch["class_ids"]
            static = static & torch.stack([cls == c for c in only]).any(0)
        nb = batch["neighbor_idx"]; idx = nb.clamp(min=0)
        st = torch.gather(static.unsqueeze(1).expand(-1, nb.shape[1], -1), 2, idx)
        batch["neighbor_idx"] = torch.where(st, torch.full_like(nb, -1), nb)
    if what == "noenv" and static_key in batch:
        batch[static_key] = torch.zeros_like(batch[static_key])
        batch[flow_key] = torch.zeros_like(batch[flow_key])
    return orig(self, batch, frame)
M.ModalityBranch.condition = condition
from crossmodal_ros.tools.import_data import main
raise SystemExit(main(sys.argv[2:]))
