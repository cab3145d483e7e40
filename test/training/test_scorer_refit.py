"""The mode-head refit (training/scorer_refit.py) on hand-made examples."""

import pytest
import torch

from crossmodal_ros.networks.cvae import ModeScorer
from crossmodal_ros.training.scorer_refit import ScorerExamples, refit_scorer, scorer_cross_entropy

T, M, C = 10, 6, 8


def rule_examples(n: int, seed: int) -> ScorerExamples:
    """The best candidate is the one whose endpoint lies furthest ahead (x at the last step):
    something the head can see in its input."""
    g = torch.Generator().manual_seed(seed)
    cands = torch.randn(n, 2, M, T, 2, generator=g)
    best = cands[..., -1, 0].argmax(-1)
    return ScorerExamples(torch.randn(n, C, generator=g), cands, best, torch.ones(n), torch.zeros(n, dtype=torch.long))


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
    zero_last = ScorerExamples(ex.cond, ex.candidates, ex.best, torch.tensor([1.0, 1.0, 1.0, 0.0]), ex.class_id)
    first3 = ScorerExamples(ex.cond[:3], ex.candidates[:3], ex.best[:3], torch.ones(3), ex.class_id[:3])
    assert scorer_cross_entropy(head, zero_last) == pytest.approx(scorer_cross_entropy(head, first3), rel=1e-6)
