"""The ``%%bash`` cell magic of the tutorials, as the docs' build runs it.

IPython's own ``%%bash`` streams the script's output in chunks as they arrive, and each chunk
becomes an output of its own, so a table printed by ``hqts`` ends up cut mid-line on the
page. This one runs the cell the same way (``bash`` reading the cell on stdin, the exit
status of the script), waits for it, and prints stdout and stderr as one block, in the order
they were written. Like IPython's, it raises :class:`subprocess.CalledProcessError` on a
non-zero exit status, which fails the documentation build. Each tutorial loads it in a
hidden first cell (``%load_ext docs_bash``); in a notebook of your own, IPython's
``%%bash`` does the same, only with streamed output.
"""

from __future__ import annotations

import subprocess
from typing import Any


def bash(line: str, cell: str) -> None:
    """Run ``cell`` with bash; print its output; raise on a non-zero exit status."""
    done = subprocess.run(
        ["bash", *line.split()],
        input=cell,
        text=True,
        stdout=subprocess.PIPE,
        stderr=subprocess.STDOUT,
        check=False,
    )
    print(done.stdout, end="")
    if done.returncode != 0:
        raise subprocess.CalledProcessError(done.returncode, "bash", output=done.stdout)


def load_ipython_extension(ipython: Any) -> None:
    """Register :func:`bash` as the ``%%bash`` cell magic (``%load_ext docs_bash``)."""
    ipython.register_magic_function(bash, magic_kind="cell", magic_name="bash")
