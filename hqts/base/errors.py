"""The project's own error types.

Every problem with user input ends in one of these, so that the CLI can print a single
``file:line: what is wrong`` line and exit with code 2 instead of a traceback.
"""

from __future__ import annotations

from pathlib import Path


class HQTSError(Exception):
    """Base class of every error raised on purpose by hqts."""


class InputError(HQTSError):
    """Bad user input: an instance or solution file, or a command-line value.

    Parameters
    ----------
    message
        What is wrong, in words a user understands.
    path
        The file concerned, if any.
    line
        1-based line number in ``path``, if known.
    field
        The name of the field or section concerned, if any.
    """

    def __init__(
        self,
        message: str,
        path: str | Path | None = None,
        line: int | None = None,
        field: str | None = None,
    ) -> None:
        self.message = message
        self.path = None if path is None else str(path)
        self.line = line
        self.field = field
        super().__init__(str(self))

    def __str__(self) -> str:
        where = ""
        if self.path is not None:
            where = self.path
            if self.line is not None:
                where += f":{self.line}"
            where += ": "
        what = f"{self.field}: " if self.field else ""
        return f"{where}{what}{self.message}"


class InstanceError(InputError):
    """An instance file that cannot be read or describes an impossible problem."""


class SolutionFileError(InputError):
    """A solution file (``.sol``) that cannot be read or does not fit its instance."""


class SolverUnavailableError(HQTSError):
    """A requested solver or sampler cannot run here (missing package, token or network)."""


class Terminated(KeyboardInterrupt):
    """SIGTERM, raised where Ctrl-C would raise KeyboardInterrupt (see ``hqts solve``).

    A subclass of :class:`KeyboardInterrupt`, so that everything that ends a run cleanly on
    Ctrl-C (the solver returns its best solution) does the same on SIGTERM.
    """
