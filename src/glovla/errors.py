"""The one error type for what a user can fix, and the names it comes under.

:class:`UserError` marks a mistake in what the user gave (a name, a file, a value) or a fault of
their environment (a full disk, a port in use, a server that does not answer). The command line
prints it as one line, ``glovla: error: <what>, <where> (<how to fix>)``, with exit status 2 and
no traceback (``glovla --debug ...`` shows the traceback). Anything else that escapes a command
is a bug in glovla and keeps its traceback.

Each subclass also derives from the built-in exception a Python caller would expect
(``KeyError`` for an unknown name, ``ValueError`` for a bad value or file, ``OSError`` for an
output location, ...), so ``except ValueError`` in user code keeps working.
"""

from __future__ import annotations


class UserError(Exception):
    """Something the user can fix; the message says what, where and how."""


class UnknownNameError(UserError, KeyError):
    """An unknown task, scene, suite or other name; the message lists the valid ones."""

    def __str__(self) -> str:  # KeyError quotes its message; this one reads as a sentence
        return str(self.args[0]) if self.args else ""


class InvalidValueError(UserError, ValueError):
    """A value out of its range or of the wrong form."""


class MissingExtraError(UserError, ImportError):
    """An optional dependency is not installed; the message names the extra to install."""


class JobFailedError(UserError, RuntimeError):
    """A job ran but could not produce what was asked (e.g. too few successful expert demos)."""


class InitStateError(UserError, IndexError):
    """An official init-state index outside the task's range."""
