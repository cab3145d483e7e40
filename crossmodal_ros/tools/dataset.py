"""``crossmodal-dataset``: extract training datasets from recordings.

    crossmodal-dataset build BAG... --out DIR [--stride-s 0.4] [--config inputs.yaml]
                       [--set key=value ...] [--modalities bev,frontal] [--workers N] [--overwrite]
                       [--remap /sensing/lidar/points:=/my/points ...]
    crossmodal-dataset generate --split {train,val,test} --recordings N --out DIR [--duration-s S]
                       [--seed-base SEED] [--workers 2] [--keep-bags] [--config inputs.yaml] [--set k=v]
    crossmodal-dataset info DIR

Each BAG is a rosbag2 directory (or .mcap/.db3 file) with ``ground_truth.npz`` and
``extrinsics.yaml`` inside or beside it (what ``crossmodal-sim`` writes). One process per bag.
``generate`` runs the simulator and writes the samples directly (``sim.generation``: same readers,
windows and rasterisation as ``build``; no bags unless --keep-bags); it resumes where a previous
run stopped (finished recordings are skipped). Default seeds: ``sim.generation.CORPUS_SEED_BASE``.
A recording whose topics have other names is read with ``--remap`` (``core.remapping``).
"""

from __future__ import annotations

import argparse
import json
import logging
import sys

from crossmodal_ros.core.config_loading import ConfigError, apply_overrides, config_from_dict, load_yaml_config
from crossmodal_ros.core.model_inputs import InputsConfig
from crossmodal_ros.core.remapping import REMAP_HELP, parse_input_remaps

LOG = logging.getLogger("crossmodal_ros.tools.dataset")


def _config(args) -> InputsConfig:
    if args.config:
        return load_yaml_config(InputsConfig, args.config, args.set)
    if args.set:
        return config_from_dict(InputsConfig, apply_overrides({}, args.set))
    return InputsConfig()


def _summary(desc: dict) -> str:
    t = desc["totals"]
    lines = [
        f"samples: {t['samples']} from {t['bags']} bag(s), {t['windows_considered']} windows considered",
        f"skipped windows: {t['skipped'] or 'none'}",
        f"agents: {t['agents']} ({t['agents_incomplete_future']} with an incomplete future, kept as context)",
        f"size: {t['bytes'] / 1e6:.1f} MB ({t['bytes_per_sample'] / 1e3:.1f} kB/sample)",
        f"flow: {desc['flow_method']}, modalities: {','.join(desc['modalities'])}",
    ]
    return "\n".join(lines)


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(prog="crossmodal-dataset", description=__doc__.splitlines()[0])
    sub = parser.add_subparsers(dest="command", required=True)
    b = sub.add_parser("build", help="extract samples from bags into shards")
    b.add_argument("bags", nargs="+", help="rosbag2 directories or files")
    b.add_argument("--out", required=True, help="dataset directory (created)")
    b.add_argument("--stride-s", type=float, default=0.4, help="time between extracted windows (s)")
    b.add_argument("--config", help="YAML InputsConfig")
    b.add_argument("--set", action="append", default=[], metavar="KEY=VALUE", help="override a config key")
    b.add_argument("--modalities", default="bev,frontal")
    b.add_argument("--workers", type=int, default=None, help="processes (default: CPU count)")
    b.add_argument("--shard-size", type=int, default=256)
    b.add_argument("--no-progress", action="store_true")
    b.add_argument("--overwrite", action="store_true", help="replace a dataset already in --out")
    b.add_argument("--remap", action="append", default=[], metavar="FROM:=TO", help=REMAP_HELP)
    g = sub.add_parser("generate", help="simulate recordings and write their samples directly")
    g.add_argument("--split", required=True, choices=("train", "val", "test"))
    g.add_argument("--recordings", type=int, required=True, help="number of recordings (seeds)")
    g.add_argument("--out", required=True, help="dataset directory (created; resumed when it exists)")
    g.add_argument("--duration-s", type=float, default=60.0, help="simulated seconds per recording")
    g.add_argument("--seed-base", type=int, default=None, help="first seed (default: per split)")
    g.add_argument("--workers", type=int, default=2, help="processes")
    g.add_argument("--keep-bags", action="store_true", help="also write each recording's rosbag2")
    g.add_argument("--agents", type=int, default=None, help="agents per scenario (default: random 24-40)")
    g.add_argument("--tracker-noise-scale", type=float, nargs=2, default=(1.0, 1.0), metavar=("LOW", "HIGH"),
                   help="per-agent multiplier of the tracker's position/heading noise, log-uniform in "
                        "[LOW, HIGH] (default 1 1: the corpus-v2 tracker, 0.15 m)")
    g.add_argument("--parked-agents", action="store_true",
                   help="publish the parked cars as tracked agents too (as real trackers do; off: corpora v2, v3)")
    g.add_argument("--kerb-parking", action="store_true",
                   help="roads get a parking lane at the kerb and the parked cars stand in it, beside the traffic "
                        "(off: on the verge beyond the sidewalk, corpora v2-v4)")
    g.add_argument("--stride-s", type=float, default=0.4, help="time between extracted windows (s)")
    g.add_argument("--config", help="YAML InputsConfig")
    g.add_argument("--set", action="append", default=[], metavar="KEY=VALUE", help="override a config key")
    g.add_argument("--modalities", default="bev,frontal")
    g.add_argument("--shard-size", type=int, default=256)
    g.add_argument("--no-progress", action="store_true")
    i = sub.add_parser("info", help="print a dataset's summary")
    i.add_argument("dir")
    args = parser.parse_args(argv)
    logging.basicConfig(level=logging.INFO, format="%(levelname)s %(name)s: %(message)s")

    if args.command == "info":
        with open(f"{args.dir}/dataset.json") as fh:
            desc = json.load(fh)
        print(_summary(desc))
        return 0

    from crossmodal_ros.core.flow import FlowMethodUnavailable
    from crossmodal_ros.data.dataset import build_dataset

    if args.command == "generate":
        from crossmodal_ros.sim.generation import GenerationConfig, generate_split, split_seeds
        try:
            config = _config(args)
            gen = GenerationConfig(duration_s=args.duration_s, num_agents=args.agents, stride_s=args.stride_s,
                                   shard_size=args.shard_size, keep_bag=args.keep_bags,
                                   tracker_noise_scale=tuple(args.tracker_noise_scale),
                                   parked_agents=args.parked_agents, kerb_parking=args.kerb_parking)
            seeds = split_seeds(args.split, args.recordings, args.seed_base)
            desc = generate_split(args.split, seeds, args.out, gen, config,
                                  tuple(m for m in args.modalities.split(",") if m), workers=args.workers,
                                  progress=not args.no_progress)
        except (ConfigError, FlowMethodUnavailable, ValueError) as err:
            print(f"crossmodal-dataset: {err}", file=sys.stderr)
            return 2
        print(_summary(desc))
        return 0

    try:
        config = _config(args)
        modalities = tuple(m for m in args.modalities.split(",") if m)
        remaps = parse_input_remaps(args.remap)
        desc = build_dataset(args.bags, args.out, config, stride_s=args.stride_s, modalities=modalities,
                             shard_size=args.shard_size, workers=args.workers, progress=not args.no_progress,
                             overwrite=args.overwrite, remaps=remaps)
    except (ConfigError, FlowMethodUnavailable, FileNotFoundError, FileExistsError, ValueError) as err:
        print(f"crossmodal-dataset: {err}", file=sys.stderr)
        return 2
    print(_summary(desc))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
