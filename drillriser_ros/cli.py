"""The ``drillriser`` command line: one sub-command per module in :mod:`drillriser_ros.commands`.

Each command module defines ``NAME``, ``HELP``, ``add_arguments(parser)`` and ``run(args) -> int``.
Bad input ends with one clear line on stderr and a non-zero exit code, never a traceback.
"""

from __future__ import annotations

import argparse
import importlib
import pkgutil
import sys
from collections.abc import Sequence

from . import __version__, commands
from .case.schema import ConfigError
from .errors import UserError

__all__ = ["UserError", "build_parser", "main"]


def _command_modules() -> list:
    mods = []
    for info in sorted(pkgutil.iter_modules(commands.__path__), key=lambda i: i.name):
        mod = importlib.import_module(f"{commands.__name__}.{info.name}")
        if hasattr(mod, "NAME"):  # a command module names its sub-command; common has none
            mods.append(mod)
    return sorted(mods, key=lambda m: getattr(m, "ORDER", 100))


def build_parser() -> argparse.ArgumentParser:
    """The argument parser with every registered sub-command."""
    parser = argparse.ArgumentParser(
        prog="drillriser",
        description="Digital twin of a deep-water drillstring-riser system (ROS 2).")
    parser.add_argument("--version", action="version", version=f"drillriser {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    for mod in _command_modules():
        p = sub.add_parser(mod.NAME, help=mod.HELP, description=mod.HELP)
        mod.add_arguments(p)
        p.set_defaults(_run=mod.run)
    return parser


#: How a file error that names its file reads (``[Errno 2] No such file or directory: 'x'``
#: becomes ``no such file: x``).
FILE_ERRORS: tuple[tuple[type[OSError], str], ...] = (
    (FileNotFoundError, "no such file"), (IsADirectoryError, "is a directory"),
    (PermissionError, "permission denied"))


def error_text(exc: BaseException) -> str:
    """The one line that reports ``exc`` to the user."""
    if isinstance(exc, OSError) and exc.filename is not None:
        for kind, text in FILE_ERRORS:
            if isinstance(exc, kind):
                return f"{text}: {exc.filename}"
    return str(exc)


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``drillriser`` console script."""
    argv = list(sys.argv[1:] if argv is None else argv)
    parser = build_parser()
    # ROS arguments (``--ros-args ...``) belong to rclpy: keep them away from argparse
    ros_args: list[str] = []
    if "--ros-args" in argv:
        i = argv.index("--ros-args")
        argv, ros_args = argv[:i], argv[i:]
    args = parser.parse_args(argv)
    args.ros_args = ros_args
    if getattr(args, "_run", None) is None:
        parser.print_help()
        return 2
    try:
        return int(args._run(args) or 0)
    except (UserError, ConfigError, FileNotFoundError, IsADirectoryError,
            PermissionError) as exc:
        print(f"drillriser {args.command}: error: {error_text(exc)}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print(f"drillriser {args.command}: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
