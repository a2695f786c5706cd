"""
``pulltoy <verb> ...``: the project's command line, one module per verb.

Each verb module defines ``add_arguments(parser)`` and ``main(args) -> int``; only the
chosen verb's module is imported, so ``pulltoy compare`` never loads rclpy.
"""

from __future__ import annotations

import argparse
import importlib
import sys

# verb -> (module, one-line help)
VERBS = {
}


def main(argv: list[str] | None = None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    parser = argparse.ArgumentParser(prog='pulltoy', description=__doc__.strip().splitlines()[0])
    verbs = parser.add_subparsers(dest='verb', metavar='VERB', required=True)
    chosen = argv[0] if argv and argv[0] in VERBS else None
    for name, (module_name, summary) in VERBS.items():
        sub = verbs.add_parser(name, help=summary, description=summary)
        if name == chosen:
            module = importlib.import_module(module_name)
            module.add_arguments(sub)
            sub.set_defaults(run=module.main)
    args = parser.parse_args(argv)
    return int(args.run(args) or 0)


if __name__ == '__main__':
    sys.exit(main())
