"""The mode-head refit (training/scorer_refit.py) on hand-made examples."""

import pytest
import torch

from crossmodal_ros.networks.cvae import ModeScorer
from crossmodal_ros.training.scorer_refit import ScorerExamples, refit_scorer, scorer_cross_entropy, soft_targets

T, M, C = 10, 6, 8


def rule_examples(n: int, seed: int) -> ScorerExamples:
    """The best candidate is the one whose endpoint lies furthest ahead (x at the last step):
    something the head can see in its input."""
    g = torch.Generator().manual_seed(seed)
    cands = torch.randn(n, 2, M, T, 2, generator=g)
    ahead = cands[..., -1, 0]
    errors = ahead.max(-1, keepdim=True).values - ahead  # zero for the furthest ahead
    return ScorerExamples(torch.randn(n, C, generator=g), cands, errors, torch.ones(n), torch.zeros(n, dtype=torch.long))


def test_refit_learns_what_the_candidates_show_and_keeps_the_best_validation_epoch():
    torch.manual_seed(0)
    head = ModeScorer(T, C, (16, 16))
    train, val = rule_examples(2000, 1), rule_examples(500, 2)
    before = scorer_cross_entropy(head, val)
    result = refit_scorer(head, train, val, epochs=5, lr=1e-2, batch_size=128, generator=torch.Generator().manual_seed(0))
    assert result.best_epoch > 0
    assert result.history[0]["val_ce"] == pytest.approx(before)
    kept = min(result.history, key=lambda r: r["val_ce"])
    assert kept["epoch"] == result.best_epoch and kept["val_ce"] < 0.7 * before
    refitted = ModeScorer(T, C, (16, 16))
    refitted.load_state_dict(result.state_dict)
    assert scorer_cross_entropy(refitted, val) == pytest.approx(kept["val_ce"], rel=1e-5)
    assert scorer_cross_entropy(head, val) == pytest.approx(before)  # the given head is not modified


def test_refit_returns_the_head_unchanged_when_validation_never_improves():
    torch.manual_seed(0)
    head = ModeScorer(T, C, (16,))
    result = refit_scorer(head, rule_examples(64, 1), rule_examples(64, 2), epochs=2, lr=0.0, batch_size=32,
                          generator=torch.Generator().manual_seed(0))
    assert result.best_epoch == 0
    for k, v in head.state_dict().items():
        assert torch.equal(result.state_dict[k], v)


def test_cross_entropy_is_weighted_per_target():
    torch.manual_seed(0)
    head = ModeScorer(T, C, (16,))
    ex = rule_examples(4, 3)
    zero_last = ScorerExamples(ex.cond, ex.candidates, ex.errors, torch.tensor([1.0, 1.0, 1.0, 0.0]), ex.class_id)
    first3 = ScorerExamples(ex.cond[:3], ex.candidates[:3], ex.errors[:3], torch.ones(3), ex.class_id[:3])
    assert scorer_cross_entropy(head, zero_last) == pytest.approx(scorer_cross_entropy(head, first3), rel=1e-6)


def test_soft_targets_are_one_hot_at_zero_temperature_and_a_softmax_of_minus_error_over_temperature():
    errors = torch.tensor([[2.0, 0.0, 1.0]])
    assert torch.equal(soft_targets(errors, 0.0), torch.tensor([[0.0, 1.0, 0.0]]))
    e = torch.exp(torch.tensor([-1.0, 0.0, -0.5]))
    assert torch.allclose(soft_targets(errors, 2.0), e / e.sum())


def left_or_right_examples(n: int, seed: int) -> ScorerExamples:
    """Three fixed candidates: 0 in the middle (error 1 m whatever happens), 1 and 2 on either
    side (0.2 m when the agent goes their way, half the time, else 4 m). Candidate 0 is never the
    closest but has the least expected error (1 m against 2.1 m)."""
    g = torch.Generator().manual_seed(seed)
    cands = torch.stack([torch.full((T, 2), v) for v in (0.0, -1.0, 1.0)]).expand(n, 1, 3, T, 2)
    left = torch.rand(n, generator=g) < 0.5
    side = torch.where(left, 0.2, 4.0)
    errors = torch.stack([torch.ones(n), side, 4.2 - side], dim=-1).unsqueeze(1)
    return ScorerExamples(torch.zeros(n, C), cands.contiguous(), errors, torch.ones(n), torch.zeros(n, dtype=torch.long))


@pytest.mark.parametrize("temperature, most_probable", [(0.0, {1, 2}), (2.0, {0})])
def test_a_soft_target_makes_the_candidate_of_least_expected_error_the_most_probable(temperature, most_probable):
    torch.manual_seed(0)
    head = ModeScorer(T, C, (16,))
    train, val = left_or_right_examples(1000, 1), left_or_right_examples(200, 2)
    result = refit_scorer(head, train, val, epochs=20, lr=1e-2, batch_size=100,
                          generator=torch.Generator().manual_seed(0), target_temperature=temperature)
    head.load_state_dict(result.state_dict)
    with torch.no_grad():
        logits = head(val.candidates[:1], val.cond[:1].unsqueeze(1))[0, 0]
    assert int(logits.argmax()) in most_probable
