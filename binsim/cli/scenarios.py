"""``binsim scenarios list``: the shipped scene recipes and sweeps, usable by name."""

from __future__ import annotations

import argparse

from binsim import scenarios


def register(sub: argparse._SubParsersAction) -> None:
    parser = sub.add_parser("scenarios", help="the shipped scenarios and sweeps (use them by name: binsim generate quick)")
    verbs = parser.add_subparsers(dest="verb", required=True)
    listing = verbs.add_parser("list", help="name, kind (scenario or sweep) and summary of every shipped file")
    listing.set_defaults(run=run_list)


def run_list(args: argparse.Namespace) -> int:
    named = scenarios.shipped()
    width = max(map(len, named))
    for name, path in named.items():
        kind, summary = scenarios.describe(path)
        print(f"{name:<{width}}  {kind:<8}  {summary}")
    print(f"(files in {scenarios.FOLDER})")
    return 0
