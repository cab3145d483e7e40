"""The model variants of the paper's ablations (Tables 1 and 5) and the trajectory-only model.

A variant name decides which components exist and which loss terms are used; everything
else (sizes) comes from :class:`crossmodal_ros.networks.config.ModelConfig`.

| name              | Env | Soc | training                           | test-time inputs |
|-------------------|-----|-----|------------------------------------|------------------|
| ``full``          | +   | +   | shared embedding, cross terms, reg | one modality     |
| ``single_modal``  | +   | +   | per-view CVAEs, no cross terms     | one modality     |
| ``fusion``        | +   | +   | c_bev and c_frontal fused          | both modalities  |
| ``no_env``        | -   | +   | as ``full``                        | one modality     |
| ``no_soc``        | +   | -   | as ``full``                        | one modality     |
| ``no_reg``        | +   | +   | as ``full`` without the regulariser| one modality     |
| ``no_env_single_modal`` | - | + | as ``single_modal``              | one modality     |
| ``no_soc_single_modal`` | + | - | as ``single_modal``              | one modality     |
| ``trajectory_only``| -  | +   | bev positions only, no rasters     | past tracks only |

The two ``*_single_modal`` rows are the paper's Table 1 Env- / Soc- rows as printed: those rows
have no multi-modal learning, so they are compared with ``single_modal`` as well as with ``full``.
"The regulariser off with best-of-N kept" (the paper's literal "w/o reg") is ``full`` with
``train.diversity_weight=0``; ``no_reg`` is the plain CVAE (one posterior sample, no diversity).
"""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class VariantSpec:
    """What a variant switches on."""

    use_env: bool = True
    use_soc: bool = True
    fusion: bool = False
    cross_terms: bool = True
    diversity: bool = True
    trajectory_only: bool = False


VARIANTS: dict[str, VariantSpec] = {
    "full": VariantSpec(),
    "single_modal": VariantSpec(cross_terms=False),
    "fusion": VariantSpec(fusion=True, cross_terms=False),
    "no_env": VariantSpec(use_env=False),
    "no_soc": VariantSpec(use_soc=False),
    "no_reg": VariantSpec(diversity=False),
    "no_env_single_modal": VariantSpec(use_env=False, cross_terms=False),
    "no_soc_single_modal": VariantSpec(use_soc=False, cross_terms=False),
    "trajectory_only": VariantSpec(use_env=False, cross_terms=False, trajectory_only=True),
}


def variant_spec(name: str) -> VariantSpec:
    """The spec of variant ``name``; a clear error for unknown names."""
    try:
        return VARIANTS[name]
    except KeyError:
        raise ValueError(f"unknown model variant {name!r}; known: {sorted(VARIANTS)}") from None
