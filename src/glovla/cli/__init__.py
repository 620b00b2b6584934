"""``glovla``: the command line. Each subcommand is a thin layer over the library, in its own
module of this package; flags come from the library's frozen config dataclasses
(:mod:`glovla.cli.flags`), and every command's numbers and output paths are checked before any work.

Examples::

    glovla demo                                   # main job on embedded defaults
    glovla tasks                                  # the LIBERO-Object task table
    glovla expert eval --episodes 50 --workers 2 --json
    glovla demos generate --task alphabet_soup --num 50 --out data/demos --workers 2
    glovla demos info data/demos/alphabet_soup_demo.hdf5
    glovla demos replay data/demos/alphabet_soup_demo.hdf5
    glovla train --data data/clips/grasp_clips.hdf5 --out ckpt/grasp --steps 3000
    glovla serve --policy ckpt:ckpt/full --port 8000
    glovla extract --demos data/demos/*_demo.hdf5 --out data/clips --r-o 0.2 --r-b 0.2
    glovla eval --method glovla --policy ckpt:ckpt --tasks alphabet_soup --out runs/eval
    glovla eval --method fullvla --policy ckpt:ckpt/full --tasks alphabet_soup --out runs/eval
    glovla report runs/eval --out runs/report
    glovla localizer train --out runs/localizer && glovla localizer error --localizer learned:runs/localizer
    glovla study offsets --episodes 10 --workers 2 --out runs/study/offsets --dry-run
    glovla plus fetch && glovla plus list
    glovla eval --suite libero_plus_object --scenes camera --method glovla --policy ckpt:ckpt --out runs/plus
"""

from __future__ import annotations

import argparse
import sys

from glovla.cli import challenge, demo, demos, evaluate, expert, localizer, plus, serve, study, tasks, train
from glovla.cli.flags import check_numbers, check_outputs
from glovla.errors import UserError

#: Subcommand modules, in the order ``glovla --help`` lists them; each has ``register(subparsers)``.
COMMANDS = (demo, tasks, expert, demos, evaluate, challenge, plus, study, serve, train, localizer)

#: Errors a command reports as ``glovla: error: ...`` with exit status 2: :class:`UserError` (what
#: the user can fix; :mod:`glovla.errors`) and the built-in errors the configs' and arguments'
#: validation raises. Anything else is a bug and keeps its traceback; ``--debug`` keeps it for all.
USAGE_ERRORS = (UserError, KeyError, ValueError, FileNotFoundError, PermissionError)


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="glovla", description=__doc__,
                                formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--debug", action="store_true", help="show the full traceback of an error instead of one line")
    sub = p.add_subparsers(dest="command", required=True)
    for module in COMMANDS:
        module.register(sub)
    return p


def main(argv=None) -> int:
    args = build_parser().parse_args(argv)
    try:
        check_numbers(args)
        check_outputs(args)
        return int(args.fn(args) or 0)
    except KeyboardInterrupt:
        print("glovla: interrupted", file=sys.stderr)
        return 130
    except USAGE_ERRORS as exc:
        if args.debug:
            raise
        msg = exc.args[0] if type(exc) is KeyError and exc.args else exc
        print(f"glovla: error: {msg}", file=sys.stderr)
        return 2
