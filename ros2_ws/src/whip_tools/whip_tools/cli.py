"""
`whip`: score movements, search strikes in-process or through the ROS 2 nodes, benchmark.

Each command is a module of whip_tools.commands (HELP, DESCRIPTION, add_arguments, main),
as ros2cli's verbs are; this module holds the table of commands and the error contract.
Run `whip --help` or `whip COMMAND --help` for the options. Every expected failure (a bad
argument, a missing or damaged file, an unreachable or inactive node, a failed episode)
ends with one line on stderr, `whip COMMAND: ...`, and exit status 2 (usage: a bad argument
or a file named that does not exist) or 1 (runtime: a damaged file, a node that is not
there, a failed episode); arguments are checked before anything is written.
"""
import argparse
import difflib
import importlib
import signal
import sys

from .arguments import UsageError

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
        command = sub.add_parser(name, help=module.HELP, description=module.DESCRIPTION)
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


def main(argv=None) -> int:
    """Run one command; expected failures end in one line on stderr, never a traceback."""
    from whip_common.services import ServiceFailed
    parser = build_parser()
    argv = sys.argv[1:] if argv is None else list(argv)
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
    except Exception as error:           # a bug: still one line, with what it was
        print(f'{command}: unexpected {type(error).__name__}: {_one_line(error)}',
              file=sys.stderr)
        return 1


def _one_line(error) -> str:
    return ' '.join(str(error).split()) or type(error).__name__


if __name__ == '__main__':
    sys.exit(main())
