"""Command line of the pipeline's stages: ``python -m hpm <stage> ...``, one per Snakemake rule."""

from __future__ import annotations

import argparse
import sys

from hpm.settings import parse_setting_id


def _collect(args: argparse.Namespace) -> None:
    from hpm.data.episodes import collect_random_episodes

    episodes = collect_random_episodes(
        args.env,
        args.split,
        parse_setting_id(args.setting),
        num_episodes=args.episodes,
        episode_length=args.episode_length,
        base_seed=args.base_seed,
    )
    episodes.save(args.out)
    print(f"wrote {len(episodes.rewards)} transitions ({episodes.num_episodes} episodes) to {args.out}")


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="python -m hpm", description=__doc__)
    stages = parser.add_subparsers(dest="stage", required=True)
    collect = stages.add_parser("collect", help="random-action episodes in one setting")
    collect.add_argument("--env", required=True)
    collect.add_argument("--split", required=True)
    collect.add_argument("--setting", required=True, help="setting id, e.g. mass1.5_damping1.5")
    collect.add_argument("--episodes", type=int, required=True)
    collect.add_argument("--episode-length", type=int, required=True)
    collect.add_argument("--base-seed", type=int, required=True)
    collect.add_argument("--out", required=True)
    collect.set_defaults(run=_collect)
    return parser


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    try:
        args.run(args)
    except (ValueError, KeyError) as error:
        print(f"hpm {args.stage}: error: {error}", file=sys.stderr)
        return 2
    return 0
