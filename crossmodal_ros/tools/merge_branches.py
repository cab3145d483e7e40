"""Lend one checkpoint's modality branches to another:
``python -m crossmodal_ros.tools.merge_branches BASE.pt --from DONOR.pt --branches frontal --out OUT.pt``.

OUT is BASE (its other branches, inference settings, metrics and recipe) with DONOR's weights for the
named branches (``inference.branch_merge``); the two must share architecture and preprocessing.
"""

from __future__ import annotations

import argparse
import hashlib
import logging
from pathlib import Path

from crossmodal_ros.inference.branch_merge import merge_branches
from crossmodal_ros.inference.checkpoint import load_checkpoint, save_checkpoint

LOG = logging.getLogger(__name__)


def file_sha256(path: str | Path) -> str:
    """The hex SHA-256 of a file's bytes (the donor's label in ``branch_sources``)."""
    return hashlib.sha256(Path(path).read_bytes()).hexdigest()


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="merge_branches", description=__doc__.splitlines()[0])
    parser.add_argument("base", type=Path, help="checkpoint whose other branches and settings are kept")
    parser.add_argument("--from", dest="donor", type=Path, required=True, help="checkpoint that lends its branches")
    parser.add_argument("--branches", nargs="+", required=True, help="modalities to take from --from (bev, frontal, frontal_m; one BASE lacks is added)")
    parser.add_argument("--name", default="", help="the merged model's name (checkpoint key 'name')")
    parser.add_argument("--out", type=Path, required=True)
    args = parser.parse_args(argv)
    logging.basicConfig(level=logging.INFO, format="%(levelname)s %(name)s: %(message)s")
    label = f"{args.donor.name} (sha256 {file_sha256(args.donor)[:12]})"
    merged = merge_branches(load_checkpoint(args.base), load_checkpoint(args.donor), tuple(args.branches), label)
    if args.name:
        merged["name"] = args.name
    save_checkpoint(args.out, merged)
    LOG.info("wrote %s: %s with %s from %s", args.out, args.base, ", ".join(args.branches), label)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
