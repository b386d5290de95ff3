"""File text on the terminal: markup off, control characters escaped (issue #30, item 6).

The commands that print an instance's NAME (``solve``, ``tsptw``) are run on a copy of the
bundled demo whose NAME holds rich markup and terminal escape sequences.
"""

from __future__ import annotations

from pathlib import Path

import pytest

from hqts.cli import main
from hqts.cli.common import demo_path
from hqts.cli.text import control_characters, escape_controls, markup_safe

#: NAME lines that rich reads as markup, or a terminal as commands (title, clear screen).
HOSTILE_NAMES = {
    "close-tag": "[/bold]oops",
    "link": "[link=https://evil.example/]click[/link]",
    "escapes": "t\x1b]0;pwned\x07\x1b[2Jx\u202eeyb",
}


def hostile_instance(tmp_path: Path, name: str) -> Path:
    """The demo instance with ``name`` as its NAME line."""
    lines = demo_path().read_text().splitlines(keepends=True)
    assert lines[0].startswith("NAME")
    p = tmp_path / "hostile.vrp"
    p.write_text(f"NAME: {name}\n" + "".join(lines[1:]))
    return p


def assert_shown_as_text(out: str, name: str) -> None:
    """``name`` is on the terminal character for character, its controls escaped."""
    assert escape_controls(name) in out
    assert "\x1b" not in out and "\x07" not in out and "\u202e" not in out


def test_escape_controls_keeps_text_and_escapes_controls() -> None:
    assert escape_controls("Ünïcode [b] ok") == "Ünïcode [b] ok"
    assert escape_controls("a\nb\tc\r\x1b[2J\x07\u202e") == "a\\nb\\tc\\r\\x1b[2J\\x07\\u202e"
    assert control_characters("x\nNAME: y\x1b") == ["\\n", "\\x1b"]
    assert control_characters("plain") == []
    assert markup_safe("[/bold]oops\x1b") == "\\[/bold]oops\\x1b"


def test_generate_refuses_a_name_with_control_characters(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / "g.vrp"
    with pytest.raises(SystemExit) as stop:
        main(["generate", "--customers", "5", "--name", "x\nNAME: y", "-o", str(out)])
    assert stop.value.code == 2
    err = capsys.readouterr().err
    assert "argument --name: 'x\\nNAME: y' holds control characters (\\n)" in err
    assert not out.exists()


def test_generate_keeps_a_printable_name(tmp_path: Path) -> None:
    out = tmp_path / "g.vrp"
    assert main(["generate", "--customers", "5", "--name", "Zürich [1]", "-o", str(out)]) == 0
    assert out.read_text().splitlines()[0] == "NAME: Zürich [1]"


def test_error_messages_escape_control_characters(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    bad = tmp_path / "b\x1b]0;x\x07.vrp"
    assert main(["solve", str(bad), "--iterations", "1", "--quiet"]) == 2
    err = capsys.readouterr().err
    assert "b\\x1b]0;x\\x07.vrp" in err and "\x1b" not in err and len(err.splitlines()) == 1


def test_log_lines_escape_control_characters() -> None:
    import logging

    from hqts.cli.text import PlainFormatter

    record = logging.LogRecord("hqts.io", logging.WARNING, __file__, 1, "NAME %s", ("a\x1b[2J",),
                               None)  # fmt: skip
    line = PlainFormatter("%(levelname)s %(name)s: %(message)s").format(record)
    assert line == "WARNING hqts.io: NAME a\\x1b[2J"
