"""The ``letsdrive`` entry point: a thin dispatcher.  Each package owns its subcommands,
which are imported only when called, so ``letsdrive drive`` never loads the evaluation or
training code."""
from __future__ import annotations

import os
import sys
from importlib import import_module

COMMANDS = {
    "maps": ("sumo_scenarios.cli", "list the map sets or render a map"),
    "drive": ("letsdrive_plugin.sim.cli", "run one seeded drive, optionally rendered to a GIF/MP4"),
    "attach": ("letsdrive_plugin.studies.cli", "drive one vehicle of your own SUMO study with a planner"),
    "evaluate": ("evaluation.cli", "batch-evaluate planners over map sets (resumable)"),
    "render": ("evaluation.cli:render_main", "animate an evaluated drive from its saved trajectory"),
    "report": ("evaluation.cli:report_main", "one markdown report comparing evaluation folders and the paper"),
    "stop-check": ("evaluation.stop_check", "score safe_stop's variants against the world rolled on (resumable)"),
    "collect": ("training.cli", "collect expert demonstrations for the networks (resumable)"),
    "train": ("training.cli:train_main", "train the policy and value networks on a dataset (resumable)"),
    "score": ("training.score", "score a checkpoint on a dataset's held-out drives (per speed band)"),
    "bench": ("letsdrive_plugin.bench", "benchmarks: porca, drive, planner, hybrid-astar, despot, raster, env, nets, memory"),
}


RESUMABLE = ("evaluate", "stop-check", "collect", "train")  # commands whose rerun goes on where they stopped


def _usage() -> str:
    lines = ["usage: letsdrive COMMAND [options]   (letsdrive COMMAND -h for a command's options;",
             "       letsdrive --version)", "", "commands:"]
    lines += [f"  {name:10s} {help_}" for name, (_, help_) in COMMANDS.items()]
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    if not argv or argv[0] in ("-h", "--help"):
        print(_usage())
        return 0
    if argv[0] in ("-V", "--version"):
        from . import package_version

        print(f"letsdrive {package_version()}")
        return 0
    name, rest = argv[0], argv[1:]
    if name not in COMMANDS:
        print(f"letsdrive: error: unknown command {name!r}; commands: {', '.join(COMMANDS)}", file=sys.stderr)
        return 2
    from sumo_scenarios.errors import UserError

    try:
        module, _, function = COMMANDS[name][0].partition(":")
        return int(getattr(import_module(module), function or "main")(rest) or 0)
    except UserError as exc:
        print(f"letsdrive {name}: error: {exc}", file=sys.stderr)
        return 2
    except BrokenPipeError:  # e.g. `letsdrive maps | head`: the reader has what it wanted
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 0
    except KeyboardInterrupt:
        again = "; rerun the same command to resume" if name in RESUMABLE else ""
        print(f"letsdrive {name}: interrupted{again}", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
