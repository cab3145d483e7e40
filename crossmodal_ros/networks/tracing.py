"""TorchScript traces of a model's networks, for inference in the node (``model.torchscript``).

Every cycle, each branch calls its networks from Python: the map CNNs, the target and neighbour
encoders, the GNN, the decoder and the mode head. Eager PyTorch pays Python's cost for every
module and every operation inside them. ``torch.jit.trace`` records each network's operations once,
on the inputs of a warm-up pass, and then replays them without that cost. At 32 agents, N = 20
that is about 1.3 ms of the 13-15 ms network stage (``docs/performance.md``, "Session 22").

A trace replays exactly the operations it recorded. It therefore fits only networks whose
operations do not depend on the data, which holds for these: their Python branches depend on the
configuration and on tensor ranks only. The sizes (agents, samples) stay free. Each trace must
reproduce its network's outputs on the recorded inputs exactly (``torch.equal``), or the eager
network stays. The traces are not frozen: freezing gained nothing more, and it may fold operations
in ways that change the numbers.

``torch.jit`` is deprecated in torch 2.13 (the pinned version), but the alternatives do not pay
here. ``torch.export`` ran no faster than eager, and ``torch.compile`` needs a C++ compiler at
run time. A trace that fails, for example under a torch without ``torch.jit``, leaves the eager
network in place. For inference only: a traced model must not be trained or saved.
"""

from __future__ import annotations

import logging
import warnings
from contextlib import contextmanager
from typing import Iterator

import torch
from torch import nn

LOG = logging.getLogger(__name__)

#: The networks of a branch (``networks.model.ModalityBranch`` attributes) that are traced.
TRACED_PARTS: tuple[str, ...] = ("external", "target_encoder", "neighbour_encoder", "gnn", "decoder", "scorer")

PartKey = tuple[str, str]  # (modality, part)


def branch_parts(model: nn.Module) -> Iterator[tuple[PartKey, nn.Module, nn.Module]]:
    """``((modality, part), branch, network)`` for every network of :data:`TRACED_PARTS` the model has."""
    for modality, branch in model.branches.items():
        for part in TRACED_PARTS:
            network = getattr(branch, part, None)
            if isinstance(network, nn.Module):
                yield (modality, part), branch, network


@contextmanager
def recorded_inputs(model: nn.Module) -> Iterator[dict[PartKey, tuple]]:
    """Within the block, the positional inputs of each network's first call, keyed ``(modality, part)``."""
    recorded: dict[PartKey, tuple] = {}
    hooks = []
    for key, _, network in branch_parts(model):
        def remember(module, args, key=key):
            recorded.setdefault(key, args)
        hooks.append(network.register_forward_pre_hook(remember))
    try:
        yield recorded
    finally:
        for hook in hooks:
            hook.remove()


def _outputs(value) -> tuple:
    return value if isinstance(value, tuple) else (value,)


def trace_parts(model: nn.Module, recorded: dict[PartKey, tuple]) -> dict[PartKey, nn.Module]:
    """Replace each network that has recorded inputs by its trace, where the trace gives exactly the
    eager network's outputs on those inputs. Returns the eager networks it replaced, by key
    (:func:`restore_parts` puts them back). Networks called with a non-tensor input (``None``) stay."""
    replaced: dict[PartKey, nn.Module] = {}
    for key, branch, network in list(branch_parts(model)):
        args = recorded.get(key)
        if args is None or not all(isinstance(a, torch.Tensor) for a in args):
            continue
        try:
            with torch.inference_mode(), warnings.catch_warnings():
                warnings.simplefilter("ignore")  # the deprecation notice and tracer notes, once per network
                traced = torch.jit.trace(network.eval(), args, check_trace=False)
                same = all(torch.equal(a, b) for a, b in zip(_outputs(network(*args)), _outputs(traced(*args))))
        except Exception as err:  # noqa: BLE001 - a trace can fail in many ways; the eager network stays
            LOG.warning("%s.%s: not traced (%s: %s); it runs eagerly", *key, type(err).__name__, err)
            continue
        if not same:
            LOG.warning("%s.%s: its trace differs from the eager network; it runs eagerly", *key)
            continue
        replaced[key] = network
        setattr(branch, key[1], traced)
    return replaced


def restore_parts(model: nn.Module, replaced: dict[PartKey, nn.Module]) -> None:
    """Put back the eager networks :func:`trace_parts` replaced."""
    for (modality, part), network in replaced.items():
        setattr(model.branches[modality], part, network)
