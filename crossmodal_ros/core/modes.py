"""K representative modes with probabilities from N sampled trajectories per agent.

The model draws N independent samples of z ~ N(0, I) per agent; a sample's chance of being
drawn is what the model believes about the future, so the share of samples that fall in a
cluster (its *mass*) estimates the probability that the future lies in that mode. The modes
are the means of a small k-means over the samples: each sample is its T x 2 positions
flattened, distance = squared Euclidean over all steps (the same for metres or pixels).

Deterministic: the first centre is the sample closest to the mean of all samples (the densest
region), the next ones farthest-point (each the sample farthest from the centres so far, so
rare manoeuvres get a mode of their own, with small mass), then ``iterations`` Lloyd steps.

Batched over agents in numpy (no per-agent loop): 32 agents x 20 samples x 6 modes takes about
0.2 ms, where one scikit-learn ``KMeans`` fit per agent (n_init=1, max_iter=10) costs about
1.5 ms each, ~50 ms for 32 agents, twice the node's whole cycle budget (measured in
``test/core/test_modes.py::test_cost`` notes and docs/performance.md).

``probabilities`` = mass ** (1 / temperature), normalised per agent; temperature 1 is the
plain cluster mass; a temperature fitted on validation data (``tools/calibration.py``) sharpens
(< 1) or flattens (> 1) it. Mode 0 is the most probable; they sum to 1 per agent.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

#: Default number of published modes (Argoverse 2 / Autoware planners use up to 6).
DEFAULT_NUM_MODES = 6
#: Lloyd iterations after the farthest-point start (converges in 3-6 on 20 samples).
DEFAULT_ITERATIONS = 8


@dataclass(frozen=True)
class Modes:
    """``trajectories`` (A, K, T, 2) float32 in the samples' units and frame, mode 0 most probable;
    ``probabilities`` (A, K) float32, sorted descending, each row sums to 1; ``assignment``
    (A, N) int64: the mode (rank) each input sample belongs to; ``mass`` (A, K) float32: the
    share of samples in each mode (the uncalibrated probability)."""

    trajectories: np.ndarray
    probabilities: np.ndarray
    assignment: np.ndarray
    mass: np.ndarray

    @property
    def num_modes(self) -> int:
        return int(self.trajectories.shape[1])


def probabilities_from_mass(mass: np.ndarray, temperature: float = 1.0) -> np.ndarray:
    """(A, K) cluster mass -> probabilities: mass ** (1 / temperature), normalised per row.
    A mode with zero mass keeps probability 0 (for any temperature)."""
    if not temperature > 0:
        raise ValueError(f"temperature must be > 0, got {temperature}")
    mass = np.asarray(mass, dtype=np.float64)
    top = np.max(mass, axis=1, keepdims=True) if mass.size else np.ones((mass.shape[0], 1))
    rel = mass / np.where(top > 0, top, 1.0)  # in [0, 1]: no overflow for small temperatures
    p = np.where(rel > 0, rel ** (1.0 / temperature), 0.0)
    total = p.sum(axis=1, keepdims=True)
    return (p / np.where(total > 0, total, 1.0)).astype(np.float32)


def select_modes(samples: np.ndarray, num_modes: int = DEFAULT_NUM_MODES, temperature: float = 1.0,
                 iterations: int = DEFAULT_ITERATIONS) -> Modes:
    """Cluster ``samples`` (A, N, T, 2) into K = min(num_modes, N) modes per agent.

    Returns ``Modes`` sorted by probability (ties: the earlier centre first). With N = 1 (or
    ``num_modes`` = 1) the single mode is the samples' mean with probability 1. Non-finite
    samples (an agent with no valid past gives NaN) come out as NaN modes with uniform
    probability; finite agents are unaffected."""
    samples = np.asarray(samples)
    if samples.ndim != 4 or samples.shape[-1] != 2:
        raise ValueError(f"samples must be (A, N, T, 2), got {samples.shape}")
    if num_modes < 1:
        raise ValueError(f"num_modes must be >= 1, got {num_modes}")
    A, N, T, _ = samples.shape
    K = min(int(num_modes), N)
    if A == 0 or N == 0:
        return Modes(np.zeros((A, K, T, 2), np.float32), np.zeros((A, K), np.float32),
                     np.zeros((A, N), np.int64), np.zeros((A, K), np.float32))
    X = samples.reshape(A, N, T * 2).astype(np.float64)
    finite = np.isfinite(X).all(axis=(1, 2))
    X = np.where(finite[:, None, None], X, 0.0)
    if K == 1:
        assign = np.zeros((A, N), np.int64)
        centres = X.mean(axis=1, keepdims=True)
    else:
        centres, assign = _kmeans(X, K, iterations)
    counts = np.stack([(assign == k).sum(axis=1) for k in range(K)], axis=1)  # (A, K)
    mass = counts / N
    order = np.argsort(-counts, axis=1, kind="stable")
    rows = np.arange(A)[:, None]
    centres = centres[rows, order]
    mass = mass[rows, order]
    rank_of = np.empty_like(order)
    rank_of[rows, order] = np.arange(K)[None, :]
    assign = rank_of[rows, assign]
    probs = probabilities_from_mass(mass, temperature)
    traj = centres.reshape(A, K, T, 2).astype(np.float32)
    if not finite.all():
        traj[~finite] = np.nan
        probs[~finite] = 1.0 / K
    return Modes(trajectories=traj, probabilities=probs, assignment=assign.astype(np.int64),
                 mass=mass.astype(np.float32))


def _sq_dist(X: np.ndarray, C: np.ndarray, xx: np.ndarray) -> np.ndarray:
    """(A, N, D), (A, K, D) -> (A, N, K) squared Euclidean distances; ``xx`` = ``(X * X).sum(-1)``
    (the Lloyd loop computes it once)."""
    d = xx[:, :, None] - 2.0 * (X @ C.transpose(0, 2, 1)) + (C * C).sum(-1)[:, None, :]
    return np.maximum(d, 0.0)


def _kmeans(X: np.ndarray, K: int, iterations: int, fixed: np.ndarray | None = None
            ) -> tuple[np.ndarray, np.ndarray]:
    """Batched Lloyd k-means from a deterministic farthest-point start. (A, N, D) ->
    centres (A, K, D), assignment (A, N). A cluster that empties keeps its last centre.
    ``fixed`` (A, D): centre 0 is this point and never moves (it is not one of the samples);
    the other K - 1 start farthest-point from it and move as usual."""
    A, _, D = X.shape
    rows = np.arange(A)
    centres = np.empty((A, K, D))
    if fixed is None:
        first = np.argmin(((X - X.mean(axis=1, keepdims=True)) ** 2).sum(-1), axis=1)
        centres[:, 0] = X[rows, first]
    else:
        centres[:, 0] = fixed
    nearest = ((X - centres[:, :1]) ** 2).sum(-1)  # (A, N) squared distance to the nearest centre
    for k in range(1, K):
        pick = np.argmax(nearest, axis=1)
        centres[:, k] = X[rows, pick]
        nearest = np.minimum(nearest, ((X - centres[:, k:k + 1]) ** 2).sum(-1))
    xx = (X * X).sum(-1)
    eye = np.eye(K)

    def update(assign: np.ndarray, previous: np.ndarray) -> np.ndarray:
        c = _means(X, assign, previous, eye)
        if fixed is not None:
            c[:, 0] = fixed
        return c

    assign = np.argmin(_sq_dist(X, centres, xx), axis=2)
    for _ in range(iterations):
        centres = update(assign, centres)
        new = np.argmin(_sq_dist(X, centres, xx), axis=2)
        if np.array_equal(new, assign):
            return centres, assign
        assign = new
    return update(assign, centres), assign


def centres_around(samples: np.ndarray, fixed: np.ndarray, num_centres: int,
                   iterations: int = DEFAULT_ITERATIONS) -> np.ndarray:
    """``num_centres`` k-means centres of ``samples`` (A, N, T, 2) around a ``fixed`` path (A, T, 2)
    that counts as one more centre and never moves -> (A, min(num_centres, N), T, 2) float32.

    Every sample belongs to its nearest centre, the fixed one included, so the free centres
    spread over the rest of the distribution instead of settling next to the fixed path (the
    mode candidates around z = 0, ``SharedCrossModalModel.mode_candidates``). Farthest-point
    start from the fixed path, then ``iterations`` Lloyd steps. An agent with a non-finite
    sample or fixed path gets NaN centres."""
    samples = np.asarray(samples)
    A, N, T, _ = samples.shape
    K = min(int(num_centres), N)
    if A == 0 or N == 0 or K < 1:
        return np.zeros((A, max(K, 0), T, 2), np.float32)
    X = samples.reshape(A, N, T * 2).astype(np.float64)
    f = np.asarray(fixed).reshape(A, T * 2).astype(np.float64)
    finite = np.isfinite(X).all(axis=(1, 2)) & np.isfinite(f).all(axis=1)
    X = np.where(finite[:, None, None], X, 0.0)
    f = np.where(finite[:, None], f, 0.0)
    centres, _ = _kmeans(X, K + 1, iterations, fixed=f)
    out = centres[:, 1:].reshape(A, K, T, 2).astype(np.float32)
    out[~finite] = np.nan
    return out


def _means(X: np.ndarray, assign: np.ndarray, previous: np.ndarray, eye: np.ndarray) -> np.ndarray:
    """Per-cluster means of ``X`` under ``assign``; an empty cluster keeps its ``previous`` centre.
    ``eye``: ``np.eye(K)`` (its rows are the one-hot assignments)."""
    onehot = eye[assign]  # (A, N, K)
    counts = onehot.sum(axis=1)  # (A, K)
    sums = onehot.transpose(0, 2, 1) @ X  # (A, K, D)
    return np.where(counts[:, :, None] > 0, sums / np.maximum(counts, 1.0)[:, :, None], previous)


def with_top_mode(modes: Modes, rows: np.ndarray, paths: np.ndarray) -> Modes:
    """``modes`` with mode 0 of the agents in ``rows`` (A,) bool replaced by ``paths`` (A, T, 2)
    (e.g. the kinematic handoff's path); the probabilities and the other modes stay."""
    traj = modes.trajectories.copy()
    traj[rows, 0] = paths[rows]
    return Modes(trajectories=traj, probabilities=modes.probabilities, assignment=modes.assignment, mass=modes.mass)


def published_modes(samples: np.ndarray, num_modes: int, temperature: float = 1.0,
                    scored: tuple[np.ndarray, np.ndarray] | None = None, handed_off: np.ndarray | None = None,
                    handoff_paths: np.ndarray | None = None) -> Modes:
    """The modes a view publishes (the node and ``crossmodal-eval`` both go through here).

    ``scored``: the mode-probability head's modes (A, K, T, 2) and softmax (A, K), most probable
    first, the kinematic handoff already applied; their probabilities get ``temperature``. Without
    it (no head, or too few samples to score), ``num_modes`` k-means modes of ``samples``
    (A, N, T, 2), and the agents in ``handed_off`` (A,) bool get their ``handoff_paths`` (A, T, 2)
    row as the top mode. Same frame and units as the inputs."""
    if scored is not None:
        trajectories, mass = scored
        return Modes(trajectories=trajectories, probabilities=probabilities_from_mass(mass, temperature),
                     assignment=np.zeros(samples.shape[:2], np.int64), mass=mass)
    modes = select_modes(samples, num_modes, temperature)
    if handed_off is not None and handed_off.any():
        modes = with_top_mode(modes, handed_off, handoff_paths)
    return modes


def single_mode(trajectories: np.ndarray) -> Modes:
    """One trajectory per agent (a kinematic baseline): (A, 1, T, 2) -> K = 1, probability 1."""
    trajectories = np.asarray(trajectories, dtype=np.float32)
    A = trajectories.shape[0]
    return Modes(trajectories=trajectories[:, :1], probabilities=np.ones((A, 1), np.float32),
                 assignment=np.zeros((A, trajectories.shape[1]), np.int64), mass=np.ones((A, 1), np.float32))


def mode_means(samples: np.ndarray, assignment: np.ndarray, num_modes: int) -> np.ndarray:
    """Per-mode means of other coordinates of the same samples (e.g. the frontal pixels of samples
    clustered in metres): ``samples`` (A, N, T, 2), ``assignment`` (A, N) ranks -> (A, K, T, 2)
    float32; a mode without samples is NaN."""
    samples = np.asarray(samples, dtype=np.float64)
    A, N, T, _ = samples.shape
    onehot = (assignment[:, :, None] == np.arange(num_modes)[None, None, :]).astype(np.float64)
    counts = onehot.sum(axis=1)  # (A, K)
    sums = np.einsum("ank,and->akd", onehot, samples.reshape(A, N, T * 2))
    with np.errstate(invalid="ignore", divide="ignore"):
        means = sums / counts[:, :, None]
    return means.reshape(A, num_modes, T, 2).astype(np.float32)
