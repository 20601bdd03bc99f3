"""The ``softgrasp`` command line: one console script, one module per verb.

Each verb module defines ``add_parser(subparsers)`` (which registers the verb and sets
``func``) so that ``softgrasp VERB --help`` documents it.
"""

from __future__ import annotations

import argparse
import sys

from .. import __version__
from ..errors import InputError
from . import localize as _localize
from . import notebooks as _notebooks
from . import reproduce as _reproduce
from . import scene as _scene
from . import trial as _trial

#: Verb modules, in the order ``--help`` lists them.
VERBS = [_scene, _localize, _reproduce, _notebooks, _trial]


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="softgrasp",
        description="Vision-guided pre- and post-grasp object localization for soft hands, in simulation.",
    )
    parser.add_argument("--version", action="version", version=f"softgrasp {__version__}")
    sub = parser.add_subparsers(dest="verb", required=True, metavar="VERB")
    for verb in VERBS:
        verb.add_parser(sub)
    return parser


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        return int(args.func(args) or 0)
    except (InputError, FileNotFoundError) as e:  # the user's to fix; anything else is a bug
        parser.exit(2, f"softgrasp {args.verb}: error: {e}\n")


if __name__ == "__main__":
    sys.exit(main())
