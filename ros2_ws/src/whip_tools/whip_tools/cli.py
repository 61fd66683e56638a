"""
`whip`: score movements, search strikes in-process or through the ROS 2 nodes, benchmark.

Each command is a module of whip_tools.commands (HELP, add_arguments, main; its docstring's
body is its --help description), as ros2cli's verbs are; this module holds the table of
commands and the error contract. Run `whip --help` or `whip COMMAND --help` for the
options. Every expected failure (a bad argument, a missing or damaged file, an unreachable
or inactive node, a failed episode) ends with one line on stderr, `whip COMMAND: ...`, and
exit status 2 (usage: a bad argument or a file named that does not exist) or 1 (runtime: a
damaged file, a node that is not there, a failed episode); arguments are checked before
anything is written. A bug (an unexpected exception) ends in one line too, naming the file
under runs/ that holds its traceback (WHIP_DEBUG=1 prints it as well).
"""
import argparse
import difflib
import importlib
import os
from pathlib import Path
import re
import signal
import sys

from .arguments import description, UsageError

# The commands, in the order `whip --help` lists them.
COMMANDS = ('episode', 'reproduce', 'optimise', 'campaign', 'adapt', 'strike', 'atlas', 'up',
            'ros', 'demo', 'replay', 'report', 'view', 'bag', 'paper', 'beyond', 'bench')


class WhipParser(argparse.ArgumentParser):
    """argparse with the error contract: one line `whip COMMAND: ...`, exit status 2."""

    def error(self, message):
        """Print one line and exit 2 (argparse would print the usage too)."""
        self.exit(2, f'{self.prog}: {message} (see `{self.prog} --help`)\n')


def command_module(name: str):
    """Return the module of command `name`."""
    return importlib.import_module(f'whip_tools.commands.{name}')


def build_parser() -> argparse.ArgumentParser:
    """Return the parser of every command."""
    parser = WhipParser(
        prog='whip', description='Whip-targeting with motor primitives (Nah et al. 2023): '
        'score movements, search strikes in-process or through the ROS 2 nodes, learn '
        'several targets and adapt to a whip, record, replay and picture bags, regenerate '
        "the paper's analyses, benchmark.")
    sub = parser.add_subparsers(dest='command', required=True)
    for name in COMMANDS:
        module = command_module(name)
        command = sub.add_parser(name, help=module.HELP, description=description(module))
        module.add_arguments(command)
        command.set_defaults(func=module.main)
    return parser


def check_long_options(parser: argparse.ArgumentParser, argv) -> None:
    """
    Refuse a --option the command does not have, naming the command and the nearest option.

    argparse would first complain of a required option missing (`--targt 3`: "--target is
    required"), or of the unknown one with the top-level usage.
    """
    for word in argv:
        if word == '--':
            return
        verbs = next((a.choices for a in parser._actions
                      if isinstance(a, argparse._SubParsersAction)), {})
        if word in verbs:
            parser = verbs[word]
            if any(a.nargs == argparse.REMAINDER for a in parser._actions):
                return                     # the rest is passed on (`whip ros run ... --ros-args`)
        elif word.startswith('--'):
            name = word.split('=', 1)[0]
            options = [o for a in parser._actions for o in a.option_strings
                       if o.startswith('--')]
            if not any(o.startswith(name) for o in options):       # argparse's abbreviations
                near = difflib.get_close_matches(name, options, n=1)
                parser.error(f'unknown option {name}' +
                             (f'; did you mean {near[0]}?' if near else ''))


# x,y,z with a negative first coordinate (`--target -1.5,0,0`): argparse would take the
# word for an option, as it takes anything starting with '-' that is not a plain number.
NEGATIVE_POINT = re.compile(r'-\d*\.?\d+(e[-+]?\d+)?(,[-+]?[\d.e+-]+)+', re.I)


def joined_negative_points(argv: list) -> list:
    """Return argv with each `--option -X,Y,Z` written `--option=-X,Y,Z`, as argparse needs."""
    joined = []
    for word in argv:
        if joined and joined[-1].startswith('--') and '=' not in joined[-1] and \
                NEGATIVE_POINT.fullmatch(word):
            joined[-1] = f'{joined[-1]}={word}'
        else:
            joined.append(word)
    return joined


def main(argv=None) -> int:
    """Run one command; expected failures end in one line on stderr, never a traceback."""
    from whip_common.services import ServiceFailed
    parser = build_parser()
    argv = joined_negative_points(sys.argv[1:] if argv is None else list(argv))
    check_long_options(parser, argv)
    args = parser.parse_args(argv)
    words = ['whip', args.command] + ([args.verb] if getattr(args, 'verb', None) else [])
    command = ' '.join(words)
    # Ctrl-C interrupts every command, even one started in a script's background, where
    # the shell leaves SIGINT ignored (and Python then keeps it so).
    signal.signal(signal.SIGINT, signal.default_int_handler)
    try:
        return args.func(args)
    except KeyboardInterrupt:
        print(f'{command}: interrupted', file=sys.stderr)
        return 130
    except (UsageError, FileNotFoundError) as error:
        print(f'{command}: {error}', file=sys.stderr)
        return 2
    except (ValueError, OSError, RuntimeError, ServiceFailed) as error:
        print(f'{command}: {_one_line(error)}', file=sys.stderr)
        return 1
    except Exception as error:           # a bug: still one line, naming where its trace is
        print(f'{command}: unexpected {type(error).__name__}: {_one_line(error)} '
              f'(traceback in {_keep_traceback(command)})', file=sys.stderr)
        return 1


def _one_line(error) -> str:
    return ' '.join(str(error).split()) or type(error).__name__


def _keep_traceback(command: str) -> str:
    """
    Write the exception being handled to a file under runs/ (else the temp dir); return it.

    WHIP_DEBUG=1 prints the traceback on stderr as well.
    """
    import tempfile
    import time
    import traceback

    from whip_common.output import runs_directory
    text = f'{command} ({" ".join(sys.argv)})\n{traceback.format_exc()}'
    if os.environ.get('WHIP_DEBUG') == '1':
        print(text, file=sys.stderr, end='')
    name = f'whip-error-{time.strftime("%Y%m%d-%H%M%S")}-{os.getpid()}.txt'
    for directory in (runs_directory(), Path(tempfile.gettempdir())):
        try:
            directory.mkdir(parents=True, exist_ok=True)
            path = directory / name
            path.write_text(text)
            return str(path)
        except OSError:
            continue
    return 'nowhere: neither runs/ nor the temp dir is writable; WHIP_DEBUG=1 prints it'


if __name__ == '__main__':
    sys.exit(main())
