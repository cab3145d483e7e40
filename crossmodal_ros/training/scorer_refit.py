"""Refit the mode-probability head on the candidates it ranks at test time.

Training teaches the head (``networks/cvae.py::ModeScorer``) to pick, among z = 0 and a few raw
prior draws, the one closest to the truth at the horizon. At test time it ranks something else:
z = 0 and k-means centres of the other draws (``SharedCrossModalModel.mode_candidates``), which
are averages of several draws and lie nearer the middle of the distribution. The refit freezes
the rest of the model and fine-tunes the head on exactly those candidates with the same
cross-entropy (``training/losses.py::mode_score_loss``'s target, weighted per class as the
recipe was): the published probabilities then mean "this published mode is the one closest to
what happens", and the most probable mode, the one a planner takes first, is picked by a head
that learned on modes like it.

Because the network below the head is frozen, every training example is computed once:
:func:`collect_examples` runs the branch on a split and keeps, per target, the condition ``c``,
``draw_sets`` independent sets of candidates (decoder space) and each candidate's error at the
horizon. :func:`refit_scorer` then trains the head for a few epochs in seconds and keeps the epoch
with the lowest validation cross-entropy.

``target_temperature`` (metres for the BEV branch) softens the target: instead of "the closest
candidate" (one-hot, 0, what training uses) the head learns the distribution
softmax(-error / temperature) over a target's candidates. The cross-entropy's minimiser is then the
expected soft target given what the head sees, whose argmax tends, as the temperature grows, to
the candidate with the least expected error: the pick a planner wants from the most probable
mode, where "most likely to be the closest" favours an outer k-means centre over z = 0.
"""

from __future__ import annotations

import copy
import logging
from dataclasses import dataclass, fields
from typing import Iterable

import torch
from torch import nn

from crossmodal_ros.training.augment import drop_semantic_channels
from crossmodal_ros.training.losses import final_step_errors

LOG = logging.getLogger(__name__)


@dataclass(frozen=True)
class ScorerExamples:
    """One split's targets: ``cond`` (A, C) float32, ``candidates`` (A, R, M, T, 2) float32 in the
    decoder's space (R draw sets of M candidates), ``errors`` (A, R, M) float32 (each candidate's
    distance to the truth at the last valid step, in the branch's units: metres for BEV),
    ``weight`` (A,) float32 (the class loss weight), ``class_id`` (A,) int64."""

    cond: torch.Tensor
    candidates: torch.Tensor
    errors: torch.Tensor
    weight: torch.Tensor
    class_id: torch.Tensor

    def __len__(self) -> int:
        return int(self.cond.shape[0])


def concat_examples(parts: list[ScorerExamples]) -> ScorerExamples:
    """Several splits' examples as one (same candidate count and draw sets)."""
    return ScorerExamples(**{f.name: torch.cat([getattr(e, f.name) for e in parts]) for f in fields(ScorerExamples)})


@torch.no_grad()
def collect_examples(model, batches: Iterable[dict[str, torch.Tensor]], modality: str, num_samples: int,
                     num_modes: int, draw_sets: int, generator: torch.Generator, latent_scale: float = 1.0,
                     mode_samples: int = 0, semantic_dropout: float = 0.0,
                     class_weights: tuple[float, ...] = ()) -> ScorerExamples:
    """Run ``model``'s ``modality`` branch over ``batches`` and keep what the head sees at test
    time (see the module docstring). ``semantic_dropout``: the share of windows whose BEV label
    channels are zeroed first (as in training, most stacks have no label topic);
    ``class_weights`` per ``AGENT_CLASSES`` index (empty: 1)."""
    branch = model.branches[modality]
    conds, cands, errors, weights, classes = [], [], [], [], []
    cw = torch.tensor(class_weights, dtype=torch.float32) if class_weights else None
    for batch in batches:
        batch = {k: v for k, v in batch.items() if isinstance(v, torch.Tensor)}
        batch = drop_semantic_channels(batch, semantic_dropout, generator)
        c, last, mask, frame = model.conditions(batch, (modality,))[modality]
        target, step_mask = model.targets(batch, modality, last, mask, frame)
        agents = mask & step_mask.any(-1)
        if not bool(agents.any()):
            continue
        sets, errs = [], []
        for _ in range(draw_sets):
            _, modes = model.mode_candidates(c, last, frame, modality, num_samples, num_modes, generator,
                                             latent_scale, mode_samples)
            decoded = branch.decoded(torch.from_numpy(modes), last, frame)
            sets.append(decoded[agents])
            errs.append(final_step_errors(decoded, target, step_mask)[agents] * branch.scale)
        conds.append(c[agents])
        cands.append(torch.stack(sets, dim=1))
        errors.append(torch.stack(errs, dim=1))
        ids = batch["class_ids"][agents].long()
        classes.append(ids)
        weights.append(cw[ids.clamp(0, len(cw) - 1)] if cw is not None else torch.ones(len(ids)))
    if not conds:
        raise ValueError(f"no {modality} targets in the data")
    return ScorerExamples(torch.cat(conds), torch.cat(cands), torch.cat(errors), torch.cat(weights),
                          torch.cat(classes))


def scorer_cross_entropy(scorer: nn.Module, examples: ScorerExamples, batch_size: int = 4096,
                         target_temperature: float = 0.0) -> float:
    """Class-weighted mean cross-entropy of ``scorer`` over every target and draw set, against
    the closest candidate (``target_temperature`` 0) or the softened target (module docstring)."""
    total = weight = 0.0
    with torch.no_grad():
        for i in range(0, len(examples), batch_size):
            ce, w = _batch_loss(scorer, examples, slice(i, i + batch_size), target_temperature)
            total += float(ce.sum())
            weight += float(w.sum())
    return total / max(weight, 1e-12)


def soft_targets(errors: torch.Tensor, temperature: float) -> torch.Tensor:
    """What the head learns from candidates' ``errors`` (..., M): softmax(-errors / temperature),
    or one-hot on the smallest error for ``temperature`` 0 (same units as the errors)."""
    if temperature <= 0.0:
        return nn.functional.one_hot(errors.argmin(-1), errors.shape[-1]).to(errors.dtype)
    return torch.softmax(-errors / temperature, dim=-1)


def _batch_loss(scorer: nn.Module, ex: ScorerExamples, rows,
                target_temperature: float = 0.0) -> tuple[torch.Tensor, torch.Tensor]:
    """Per (target, draw set) weighted cross-entropy and its weights, flattened."""
    cand = ex.candidates[rows]  # (b, R, M, T, 2)
    c = ex.cond[rows].unsqueeze(1).expand(-1, cand.shape[1], -1)  # (b, R, C)
    logits = scorer(cand, c)  # (b, R, M)
    target = soft_targets(ex.errors[rows], target_temperature)
    ce = nn.functional.cross_entropy(logits.reshape(-1, logits.shape[-1]), target.reshape(-1, target.shape[-1]),
                                     reduction="none")
    w = ex.weight[rows].unsqueeze(1).expand(-1, cand.shape[1]).reshape(-1)
    return ce * w, w


@dataclass(frozen=True)
class RefitResult:
    """``state_dict`` of the head at ``best_epoch`` (0 = the head as it came, never beaten on
    validation) and per epoch ``history`` rows ``{"epoch", "train_ce", "val_ce"}`` (epoch 0: before)."""

    state_dict: dict[str, torch.Tensor]
    best_epoch: int
    history: list[dict[str, float]]


def refit_scorer(scorer: nn.Module, train: ScorerExamples, val: ScorerExamples, epochs: int, lr: float,
                 batch_size: int, generator: torch.Generator, progress=None,
                 target_temperature: float = 0.0) -> RefitResult:
    """Fine-tune a copy of ``scorer`` with Adam on ``train`` (class-weighted cross-entropy against
    the targets of ``target_temperature``, module docstring; shuffled each epoch) and keep the
    epoch with the lowest ``val`` cross-entropy (same targets).
    ``progress(epoch, row)`` is called after each epoch (a tqdm update, a log line)."""
    tau = target_temperature
    head = copy.deepcopy(scorer).train()
    for p in head.parameters():
        p.requires_grad_(True)
    opt = torch.optim.Adam(head.parameters(), lr=lr)
    history = [{"epoch": 0, "train_ce": scorer_cross_entropy(head, train, target_temperature=tau),
                "val_ce": scorer_cross_entropy(head, val, target_temperature=tau)}]
    best_epoch, best_state = 0, copy.deepcopy(head.state_dict())
    for epoch in range(1, epochs + 1):
        order = torch.randperm(len(train), generator=generator)
        total = weight = 0.0
        for i in range(0, len(train), batch_size):
            ce, w = _batch_loss(head, train, order[i:i + batch_size], tau)
            loss = ce.sum() / w.sum().clamp(min=1e-12)
            opt.zero_grad()
            loss.backward()
            opt.step()
            total += float(ce.sum().detach())
            weight += float(w.sum())
        row = {"epoch": epoch, "train_ce": total / max(weight, 1e-12),
               "val_ce": scorer_cross_entropy(head, val, target_temperature=tau)}
        history.append(row)
        if row["val_ce"] < history[best_epoch]["val_ce"]:
            best_epoch, best_state = epoch, copy.deepcopy(head.state_dict())
        if progress is not None:
            progress(epoch, row)
    LOG.info("scorer refit: validation cross-entropy %.4f -> %.4f (epoch %d of %d)", history[0]["val_ce"],
             history[best_epoch]["val_ce"], best_epoch, epochs)
    return RefitResult(best_state, best_epoch, history)
