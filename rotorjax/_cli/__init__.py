"""The `rotorjax` command line: `rotorjax demo`, and one subcommand per task.

Every subcommand but `demo` takes the same rotor description (`--preset`, `--set NAME=VALUE`,
`--params FILE`; or an FE rotor, `--rotor FILE` with `--rub-node` or rubs `--rub NAME:K`,
`--modes`, ...), the same speed choice (`--speed-ratio` xor `--speed`) and the same
integration names as the library (`--revolutions`, `--keep`, `--samples-per-revolution`,
`--max-steps`, per revolution). Each run writes into its own run folder `OUT/RUN/`, where
RUN names the preset, every parameter set differently from the preset, the speed (and
for a sweep the control and its range); `OUT/RUN/params.json` records the full parameter
set and every setting, `OUT/RUN/run.json` every argument (`--params OUT/RUN/run.json`
repeats the run exactly; options given beside it override the record). A run folder
that already holds results is refused (exit 2) unless `--force` is given, which replaces
them; the output folder is checked (created, written, removed again) before any work.

Each command writes its result as a netCDF file (`rotorjax.load` reads it back, plain
xarray opens it) next to its figures; `rotorjax plot FILE` redraws them.

Exit codes: 0 success; 1 a numerical failure (a solve failed, sweep members failed, a fit
that is not a success); 2 bad input (an argument, a parameter, a missing or unreadable
file), reported in one line on stderr before any output folder is created.
"""

import sys

from . import _demo, _identify, _map, _plot, _simulate, _sweep
from ._args import Parser, UserError, formatter
from ._runs import repeat, run_record

# The subcommands in the order the help lists them; each module gives `add_parser(sub)`.
COMMANDS = (_demo, _simulate, _sweep, _map, _identify, _plot)


def build_parser() -> Parser:
    """The `rotorjax` parser: --version, and one subparser per module of `COMMANDS`."""
    from .. import __version__

    parser = Parser(
        prog="rotorjax",
        description=__doc__,
        formatter_class=formatter,
        epilog="example:\n  rotorjax simulate --preset sym1 --set c=4820 --speed-ratio 1.54\n"
        "  rotorjax COMMAND --help   (each command's options and an example)",
    )
    parser.add_argument("--version", action="version", version=f"rotorjax {__version__}")
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")
    for command in COMMANDS:
        command.add_parser(sub)
    return parser


def main(argv=None) -> int:
    """Run the command line on `argv` (default `sys.argv[1:]`); returns the exit code."""
    argv = sys.argv[1:] if argv is None else list(argv)
    parser = build_parser()
    try:
        record = run_record(argv) if argv and not argv[0].startswith("-") else None
        args = parser.parse_args(argv) if record is None else repeat(parser, argv, *record)
    except SystemExit as stop:  # argparse: --help, --version (0) or a usage error (2)
        return stop.code if isinstance(stop.code, int) else 2
    except UserError as error:
        print(f"rotorjax {argv[0]}: error: {error}", file=sys.stderr)
        return 2
    args.argv = argv
    if getattr(args, "preset", "") is None and getattr(args, "rotor", None) is None:
        args.preset = getattr(args, "preset_default", None)  # sweep's and map's asym2
    try:
        return args.run(args)
    except UserError as error:
        print(f"rotorjax {args.command}: error: {error}", file=sys.stderr)
        return 2
