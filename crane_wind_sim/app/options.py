"""What every subcommand of crane-wind-sim shares: the program's name, checked numbers, one-line errors."""

from __future__ import annotations

import argparse
import re
import sys
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from typing import Any, NoReturn

from ..core.checks import NumberError, number
from ..errors import CliError, one_line

PROG = 'crane-wind-sim'


class Parser(argparse.ArgumentParser):
    """An argument parser whose errors are one line (and exit 2), as every other error of the command."""

    def error(self, message: str) -> NoReturn:
        """Print the problem on one line, the option first when a check named it; exit 2."""
        found = re.fullmatch(r'argument ([^:]+): (-.*)', message, flags=re.DOTALL)
        text = found.group(2) if found else message
        self.exit(2, f'{PROG}: error: {" ".join(text.split())} (see {self.prog} --help)\n')


def numeric(option: str, **bounds: Any) -> Callable[[str], float]:
    """Return the argparse type of a numeric option: the text as a number that passes core.checks.number()."""
    integer = bool(bounds.get('integer'))

    def parse(text: str) -> float:
        try:
            value: float = int(text) if integer else float(text)
        except ValueError:
            msg = f'{option} must be {"a whole number" if integer else "a number"}, got {text!r}'
            raise argparse.ArgumentTypeError(msg) from None
        try:
            return number(option, value, **bounds)
        except NumberError as exc:
            raise argparse.ArgumentTypeError(str(exc)) from None

    parse.__name__ = option
    parse.bounds = bounds  # type: ignore[attr-defined]  # for the tests: which options are checked
    return parse


def say(text: str) -> None:
    """Print a progress line on stderr."""
    print(f'{PROG}: {text}', file=sys.stderr, flush=True)


def warn(text: str) -> None:
    """Print a warning on stderr."""
    print(f'{PROG}: warning: {text}', file=sys.stderr)


@contextmanager
def ros_errors() -> Iterator[None]:
    """Turn rclpy's errors (bad names, failed initialisation) into one-line CliErrors."""
    try:
        yield
    except Exception as exc:
        if not type(exc).__module__.startswith('rclpy'):
            raise
        raise CliError(one_line(exc)) from None
