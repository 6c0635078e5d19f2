"""The `surfstudy` command: one entry point, one subcommand per job.

Each package that offers a command holds it in its own ``cli.py`` with two functions,
``add_arguments(parser)`` and ``run(args) -> int``; this module only lists them, so adding a
subcommand is one line in ``COMMANDS``. Modules are imported lazily: ``surfstudy analyze``
never imports MuJoCo or open3d.
"""

from __future__ import annotations

import argparse
import importlib
import sys
from collections.abc import Sequence

#: subcommand -> (module holding add_arguments/run, one-line help)
COMMANDS: dict[str, tuple[str, str]] = {
    "segment": ("segmentation.cli", "fit a surface model to a point cloud from contact points"),
    "pipeline": ("interfaces.cli", "segment, reconstruct, crop, plan and validate on the robot"),
    "analyze": ("study.commands.analyze", "score, test and report a study or tidy CSVs"),
    "init": ("study.commands.init", "create a study directory from a protocol, with its plan"),
    "plan": ("study.commands.plan", "show the counterbalanced order of a study's conditions"),
    "status": ("study.commands.status", "show how far a study is and what runs next"),
    "export": ("study.commands.export", "export a study's data: tidy CSVs, events, Psych-DS"),
    "tools": ("workpieces.cli", "list the finishing tools (pad, maximum force, default for)"),
    "demo": ("study.demo", "run the built-in default job end to end"),
    "simulate": ("study.commands.simulate", "run a study end to end with simulated participants"),
    "resume": (
        "study.commands.resume",
        "continue a simulated study at its first unfinished session",
    ),
    "power": ("study.cli_power", "estimate the power of a protocol's hypotheses by simulation"),
    "session": ("study.cli_session", "run one real participant's sessions in the browser"),
}


#: exit status after Ctrl-C (128 + SIGINT, as shells report it)
EXIT_INTERRUPTED = 130


class CommandError(Exception):
    """A command failed for a reason the user can fix; printed without a traceback."""


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="surfstudy",
        description="Run, simulate and analyse user studies of task-centric robot programming "
        "for surface finishing.",
    )
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", required=True)
    for name, (module_name, help_text) in COMMANDS.items():
        p = sub.add_parser(name, help=help_text, description=help_text)
        p.set_defaults(_module=module_name)
        # Argument definitions are cheap; import only when the subcommand is chosen.
        if _chosen(name):
            importlib.import_module(module_name).add_arguments(p)
    return parser


def _chosen(name: str) -> bool:
    args = [a for a in sys.argv[1:] if not a.startswith("-")]
    return bool(args) and args[0] == name


def main(argv: Sequence[str] | None = None) -> int:
    if argv is not None:
        sys.argv = ["surfstudy", *argv]
    parser = build_parser()
    args = parser.parse_args(sys.argv[1:])
    try:
        module = importlib.import_module(args._module)
        return int(module.run(args) or 0)
    except KeyboardInterrupt:
        print(f"surfstudy {args.command}: interrupted", file=sys.stderr)
        return EXIT_INTERRUPTED
    except (ValueError, KeyError, FileNotFoundError, CommandError) as exc:
        # Library errors subclass ValueError/KeyError and carry a full message.
        msg = exc.args[0] if isinstance(exc, KeyError) and exc.args else exc
        print(f"surfstudy {args.command}: error: {msg}", file=sys.stderr)
        return 2


if __name__ == "__main__":  # pragma: no cover
    raise SystemExit(main())
