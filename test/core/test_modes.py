"""K modes with probabilities from N samples (core/modes.py), on hand-made sample sets."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from crossmodal_ros.core.modes import (
    centres_around,
    probabilities_from_mass,
    published_modes,
    select_modes,
    single_mode,
)


def straight(end_x: float, end_y: float, steps: int = 10) -> np.ndarray:
    """(T, 2) from the origin to (end_x, end_y) in equal steps."""
    f = np.arange(1, steps + 1)[:, None] / steps
    return f * np.array([end_x, end_y])


def three_groups() -> np.ndarray:
    """One agent, 20 samples: 12 go straight to x=20, 6 turn left to y=+10, 2 turn right to y=-10."""
    s = [straight(20.0, 0.0)] * 12 + [straight(15.0, 10.0)] * 6 + [straight(15.0, -10.0)] * 2
    return np.stack(s)[None].astype(np.float32)


def test_probabilities_are_the_cluster_mass_sorted_descending():
    m = select_modes(three_groups(), num_modes=3)
    assert np.allclose(m.probabilities[0], [0.6, 0.3, 0.1])
    assert np.allclose(m.trajectories[0, 0, -1], [20.0, 0.0])
    assert np.allclose(m.trajectories[0, 1, -1], [15.0, 10.0])
    assert np.allclose(m.trajectories[0, 2, -1], [15.0, -10.0])


def test_assignment_gives_each_sample_its_mode_rank():
    m = select_modes(three_groups(), num_modes=3)
    assert m.assignment[0].tolist() == [0] * 12 + [1] * 6 + [2] * 2


def test_six_modes_from_three_groups_still_sum_to_one_and_cover_the_rare_turn():
    m = select_modes(three_groups(), num_modes=6)
    assert m.trajectories.shape == (1, 6, 10, 2)
    assert np.isclose(m.probabilities.sum(), 1.0)
    assert np.all(np.diff(m.probabilities[0]) <= 1e-7)
    ends = m.trajectories[0, :, -1]
    assert np.min(np.linalg.norm(ends - [15.0, -10.0], axis=1)) < 1e-5


def test_a_mode_is_the_mean_of_its_samples():
    s = np.stack([straight(20.0, 1.0), straight(20.0, -1.0), straight(0.0, 30.0), straight(0.0, 30.0)])[None]
    m = select_modes(s, num_modes=2)
    assert np.allclose(m.probabilities[0], [0.5, 0.5])
    means = sorted(tuple(np.round(t[-1], 5)) for t in m.trajectories[0])
    assert means == [(0.0, 30.0), (20.0, 0.0)]


def test_one_sample_or_one_mode_gives_probability_one():
    one = select_modes(three_groups()[:, :1], num_modes=6)
    assert one.trajectories.shape == (1, 1, 10, 2) and one.probabilities.tolist() == [[1.0]]
    k1 = select_modes(three_groups(), num_modes=1)
    assert k1.probabilities.tolist() == [[1.0]]
    assert np.allclose(k1.trajectories[0, 0], three_groups()[0].mean(axis=0))


def test_single_mode_for_a_kinematic_baseline():
    m = single_mode(np.zeros((3, 1, 10, 2)))
    assert m.trajectories.shape == (3, 1, 10, 2) and m.probabilities.tolist() == [[1.0]] * 3


def test_agents_are_independent_and_the_result_is_deterministic():
    rng = np.random.default_rng(3)
    s = rng.normal(size=(5, 20, 10, 2)).astype(np.float32)
    both = select_modes(s)
    alone = select_modes(s[2:3])
    assert np.array_equal(both.trajectories[2:3], alone.trajectories)
    assert np.array_equal(select_modes(s).probabilities, both.probabilities)


def test_a_nan_agent_does_not_spoil_the_others():
    s = np.concatenate([three_groups(), np.full((1, 20, 10, 2), np.nan, np.float32)])
    m = select_modes(s, num_modes=3)
    assert np.allclose(m.probabilities[0], [0.6, 0.3, 0.1])
    assert np.isnan(m.trajectories[1]).all() and np.allclose(m.probabilities[1], 1 / 3)


def test_temperature_sharpens_and_flattens_the_mass():
    mass = np.array([[0.6, 0.3, 0.1, 0.0]])
    assert np.allclose(probabilities_from_mass(mass, 1.0), mass)
    sharp = probabilities_from_mass(mass, 0.5)
    assert np.allclose(sharp, np.array([[0.36, 0.09, 0.01, 0.0]]) / 0.46)
    flat = probabilities_from_mass(mass, 1e6)
    assert np.allclose(flat[0, :3], 1 / 3, atol=1e-4) and flat[0, 3] == 0.0
    with pytest.raises(ValueError):
        probabilities_from_mass(mass, 0.0)


def test_no_agents():
    m = select_modes(np.zeros((0, 20, 10, 2)))
    assert m.trajectories.shape == (0, 6, 10, 2) and m.probabilities.shape == (0, 6)


@settings(max_examples=40, deadline=None)
@given(a=st.integers(1, 4), n=st.integers(1, 25), k=st.integers(1, 8), seed=st.integers(0, 2**16),
       temperature=st.floats(0.2, 5.0))
def test_fuzz_probabilities_sorted_in_unit_interval_summing_to_one(a, n, k, seed, temperature):
    s = np.random.default_rng(seed).normal(scale=5.0, size=(a, n, 10, 2)).astype(np.float32)
    m = select_modes(s, num_modes=k, temperature=temperature)
    assert m.trajectories.shape == (a, min(k, n), 10, 2)
    assert np.all((m.probabilities >= 0) & (m.probabilities <= 1))
    assert np.allclose(m.probabilities.sum(axis=1), 1.0, atol=1e-5)
    assert np.all(np.diff(m.probabilities, axis=1) <= 1e-6)
    assert np.all((m.assignment >= 0) & (m.assignment < min(k, n)))
    assert np.allclose(m.mass.sum(axis=1), 1.0, atol=1e-5)


def test_centres_around_a_fixed_path_leave_its_region_to_it():
    """Fixed path at the origin; two samples near it, two near (10, 0.5): the one free centre is
    the mean of the far pair (the near pair belongs to the fixed centre), where an ordinary
    two-means would also put a centre at the near pair's mean instead of the fixed path."""
    samples = np.array([[[[0.1, 0.0]], [[-0.1, 0.0]], [[10.0, 0.0]], [[10.0, 1.0]]]])  # (1, 4, T=1, 2)
    out = centres_around(samples, np.zeros((1, 1, 2)), 1)
    assert out.shape == (1, 1, 1, 2) and out.dtype == np.float32
    np.testing.assert_allclose(out[0, 0, 0], [10.0, 0.5])


def test_centres_around_start_farthest_from_the_fixed_path_and_stay_off_it():
    """Three groups on a line (x = 0, 5, 20, fixed path at x = 0): two free centres take the
    groups at 5 and 20; none sits on the fixed one's group."""
    xs = [0.0, 0.2, 5.0, 5.2, 20.0, 20.2]
    samples = np.array([[[[x, 0.0]] for x in xs]])
    out = centres_around(samples, np.zeros((1, 1, 2)), 2)
    np.testing.assert_allclose(sorted(out[0, :, 0, 0]), [5.1, 20.1], atol=1e-6)


def test_centres_around_caps_at_the_sample_count_and_nans_a_bad_agent():
    samples = np.stack([np.stack([straight(10.0, 0.0), straight(0.0, 10.0)]),
                        np.stack([straight(10.0, 0.0), np.full((10, 2), np.nan)])])  # (2, 2, 10, 2)
    out = centres_around(samples, np.zeros((2, 10, 2)), 5)
    assert out.shape == (2, 2, 10, 2)
    assert np.isfinite(out[0]).all() and np.isnan(out[1]).all()


def test_published_modes_are_the_heads_when_it_scored_them_with_the_temperature_on_its_softmax():
    samples = np.zeros((1, 4, 3, 2), np.float32)
    head_modes = np.arange(2 * 3 * 2, dtype=np.float32).reshape(1, 2, 3, 2)
    softmax = np.array([[0.8, 0.2]], np.float32)
    modes = published_modes(samples, 6, 0.5, scored=(head_modes, softmax))
    assert np.array_equal(modes.trajectories, head_modes)
    assert np.allclose(modes.probabilities, [[0.64 / 0.68, 0.04 / 0.68]])


def test_published_modes_without_a_score_cluster_the_samples_and_give_handed_off_agents_the_filter_path():
    rng = np.random.default_rng(0)
    samples = rng.normal(size=(3, 20, 10, 2)).astype(np.float32)
    paths = np.full((3, 10, 2), 7.0, np.float32)
    taken = np.array([False, True, False])
    plain = select_modes(samples, 6)
    modes = published_modes(samples, 6, 1.0, handed_off=taken, handoff_paths=paths)
    assert np.array_equal(modes.trajectories[1, 0], paths[1])
    assert np.array_equal(modes.trajectories[[0, 2]], plain.trajectories[[0, 2]])
    assert np.array_equal(modes.trajectories[1, 1:], plain.trajectories[1, 1:])
    assert np.array_equal(modes.probabilities, plain.probabilities)
