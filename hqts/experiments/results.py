"""The results CSV of a sweep: one row per run, appended as each run ends, so that a
rerun of the same sweep resumes where it stopped.

A row is one write followed by ``fsync``; a damaged last record (cut by a crash, a full
disk or a kill) is recognised, set aside in ``<csv>.damaged`` and run again; a file with
another header is refused.
"""

from __future__ import annotations

import csv
import io
import json
import logging
import os
from collections.abc import Callable, Iterator, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from hqts.base.errors import InputError
from hqts.experiments.runs import (
    CSV_FIELDS,
    LEGACY_CSV_FIELDS,
    PRE_ANYTIME_CSV_FIELDS,
    RunRow,
    RunSpec,
)

logger = logging.getLogger(__name__)


@dataclass
class CSVScan:
    """A results CSV read record by record, with what is damaged in it.

    Attributes
    ----------
    header
        The column names of the first line (empty for a new or empty file).
    records
        ``(line, record)`` for every sound record after the header, ``line`` being the
        1-based line on which it starts.
    damaged_lines
        First lines of the damaged records *before* the last one: they are ignored (and
        their runs done again) but left in the file, since good rows follow them.
    tail_offset
        Byte offset at which a damaged last record starts, or ``None`` when the file ends
        with a sound record.
    tail_line
        The line on which that damaged last record starts (0 when there is none).
    tail_lines
        Physical lines in the damaged last record.
    """

    header: list[str] = field(default_factory=list)
    records: list[tuple[int, dict[str, str]]] = field(default_factory=list)
    damaged_lines: list[int] = field(default_factory=list)
    tail_offset: int | None = None
    tail_line: int = 0
    tail_lines: int = 0


RecordCheck = Callable[[dict[str, str]], None]


def _split_records(data: bytes) -> Iterator[tuple[int, int, int, bytes]]:
    """``(offset, first line, physical lines, bytes)`` of each CSV record of ``data``.

    A record ends at a newline outside quotes. Quotes are escaped by doubling them in CSV,
    so a record is inside a quoted field exactly when it holds an odd number of ``"``;
    counting them gives the same split as :mod:`csv` and, unlike it, the byte offsets.
    """
    offset, line, start, start_line, quotes, count = 0, 1, 0, 1, 0, 0
    for raw in data.split(b"\n"):
        end = offset + len(raw) + 1  # the newline split() removed
        count += 1
        quotes += raw.count(b'"')
        if quotes % 2 == 0 or end > len(data):
            yield start, start_line, count, data[start : min(end, len(data))]
            start, start_line, quotes, count = end, line + 1, 0, 0
        offset = end
        line += 1


def _parse_record(chunk: bytes) -> list[str] | None:
    """The fields of one complete record, or ``None`` when it is cut or unparsable."""
    if not chunk.endswith(b"\n") or chunk.count(b'"') % 2:
        return None
    try:
        rows = list(csv.reader(io.StringIO(chunk.decode("utf-8"), newline="")))
    except (csv.Error, UnicodeDecodeError):
        return None
    return rows[0] if len(rows) == 1 else None


def scan_csv(
    path: str | Path, columns: Sequence[str] | None = None, check: RecordCheck | None = None
) -> CSVScan:
    """Read a CSV written by :func:`append_record`, finding what a crash may have damaged.

    A record is damaged when it lacks its final newline, ends inside a quoted field, has a
    number of fields other than the header's, or fails ``check``. A damaged *last* record is
    what a crash in the middle of an append leaves: :func:`repair_tail` cuts it off.

    Parameters
    ----------
    path
        The CSV; a missing file scans as empty.
    columns
        The header the file must have; ``None`` accepts the file's own.
    check
        Raises ``ValueError`` (or ``TypeError``/``KeyError``) on a record that is not sound.

    Raises
    ------
    InputError
        For a file that is not UTF-8 text, or whose header is not ``columns``.
    """
    p = Path(path)
    scan = CSVScan()
    if not p.exists() or p.stat().st_size == 0:
        return scan
    try:
        data = p.read_bytes()
    except OSError as exc:
        raise InputError(f"cannot be read ({exc.strerror or exc})", p) from None
    _check_text(p, data)
    chunks = list(_split_records(data))
    off, line, nlines, first = chunks[0]
    head = _parse_record(first)
    if head is None or (columns is not None and head != list(columns)):
        if columns is not None and _is_cut_header(first, columns) and len(chunks) == 1:
            # A crash while writing the header of a new file: nothing but the cut header.
            scan.header = list(columns)
            scan.tail_offset, scan.tail_line, scan.tail_lines = off, line, nlines
            return scan
        expected = ",".join(columns) if columns is not None else "a CSV header"
        raise InputError(
            f"the header is not that of this results file (expected {expected}); "
            "choose another file name",
            p,
            1,
        )
    scan.header = head
    width = len(head)
    body = [c for c in chunks[1:] if c[3].strip()]  # blank lines are no records
    for k, (off, line, nlines, chunk) in enumerate(body):
        fields_ = _parse_record(chunk)
        ok = fields_ is not None and len(fields_) == width
        if ok and fields_ is not None:
            rec = dict(zip(head, fields_, strict=True))
            try:
                if check is not None:
                    check(rec)
            except (ValueError, TypeError, KeyError):
                ok = False
            else:
                scan.records.append((line, rec))
        if not ok:
            if k == len(body) - 1:
                scan.tail_offset, scan.tail_line, scan.tail_lines = off, line, nlines
            else:
                scan.damaged_lines.append(line)
    return scan


def _check_text(path: Path, data: bytes) -> None:
    """Refuse a binary file: appending rows to it would damage it further."""
    if b"\x00" in data:
        line = data[: data.index(b"\x00")].count(b"\n") + 1
        raise InputError("not a CSV text file (contains NUL bytes)", path, line)
    try:
        data.decode("utf-8")
    except UnicodeDecodeError as exc:
        line = data[: exc.start].count(b"\n") + 1
        raise InputError(f"not a UTF-8 CSV text file ({exc.reason})", path, line) from None


def _is_cut_header(chunk: bytes, columns: Sequence[str]) -> bool:
    header = (",".join(columns) + "\n").encode("utf-8")
    return not chunk.endswith(b"\n") and header.startswith(chunk)


def repair_tail(path: str | Path, scan: CSVScan) -> int:
    """Cut a damaged last record off the file; return the physical lines removed.

    The cut text is appended to ``<path>.damaged`` first, so that nothing the file held is
    lost; the next row then starts on a clean line.
    """
    if scan.tail_offset is None:
        return 0
    p = Path(path)
    with p.open("rb+") as fh:
        fh.seek(scan.tail_offset)
        cut = fh.read()
        keep = p.with_name(p.name + ".damaged")
        with keep.open("ab") as side:
            side.write(cut if cut.endswith(b"\n") else cut + b"\n")
            side.flush()
            os.fsync(side.fileno())
        fh.truncate(scan.tail_offset)
        fh.flush()
        os.fsync(fh.fileno())
    logger.warning(
        "%s: dropped %d damaged line(s) at the end, from line %d (a run cut by a crash; "
        "it is run again); the text is kept in %s",
        p,
        scan.tail_lines,
        scan.tail_line,
        keep,
    )
    lines = scan.tail_lines
    scan.tail_offset, scan.tail_line, scan.tail_lines = None, 0, 0
    return lines


def _check_run_record(rec: dict[str, str]) -> None:
    """A bench row is sound when it parses and its ``info`` is empty or a JSON object."""
    RunRow.from_csv(dict(rec))
    info = rec.get("info") or ""
    if info and not isinstance(json.loads(info), dict):
        raise ValueError("info is not a JSON object")


class ResultsCSV:
    """The append-only results file.

    Rows are appended one at a time, each in one write followed by ``fsync``, so that a
    crash loses at most the run in progress. A damaged last line (cut by a crash) is cut
    off before the next append and its run done again; a file with another header, or
    not a text file, is refused (:class:`hqts.base.errors.InputError`).
    """

    def __init__(self, path: str | Path) -> None:
        self.path = Path(path)
        self._warned: set[int] = set()

    def columns(self) -> tuple[str, ...]:
        """The header of the file: :data:`CSV_FIELDS`, or that of an older file not yet
        migrated: :data:`LEGACY_CSV_FIELDS` (no ``instance_sha256``) or
        :data:`PRE_ANYTIME_CSV_FIELDS` (no anytime columns)."""
        try:
            with self.path.open("rb") as fh:
                first = fh.readline().rstrip(b"\r\n")
        except OSError:
            return CSV_FIELDS
        for older in (LEGACY_CSV_FIELDS, PRE_ANYTIME_CSV_FIELDS):
            if first == ",".join(older).encode():
                return older
        return CSV_FIELDS

    def scan(self) -> CSVScan:
        """The file's sound rows and damage (see :func:`scan_csv`)."""
        scan = scan_csv(self.path, self.columns(), _check_run_record)
        for line in scan.damaged_lines:
            if line not in self._warned:  # once per line, however often the file is read
                self._warned.add(line)
                logger.warning(
                    "%s:%d: damaged row ignored (its run is done again)", self.path, line
                )
        return scan

    def check(self) -> None:
        """Raise :class:`hqts.base.errors.InputError` when the file cannot take bench rows."""
        scan_csv(self.path, self.columns(), _check_run_record)

    def repair(self) -> int:
        """Cut a damaged last row off the file; return the lines removed."""
        return repair_tail(self.path, self.scan())

    def migrate(self, specs: Sequence[RunSpec] = ()) -> Path | None:
        """Give a CSV of an older layout the columns it lacks (``instance_sha256``, the
        anytime columns); see :func:`migrate_legacy_csv`. Returns the copy of the old
        file, or ``None`` when there was nothing to migrate."""
        old = self.columns()
        if old == CSV_FIELDS:
            return None
        return migrate_legacy_csv(self.path, specs, old)

    def rows(self) -> list[RunRow]:
        """Every sound row, in file order (a damaged last line is left out)."""
        return [RunRow.from_csv(dict(rec)) for _, rec in self.scan().records]

    def latest(self) -> list[RunRow]:
        """One row per run: the last one written (a retried run replaces its failure)."""
        by_key: dict[tuple[str, str, str, int, str], RunRow] = {}
        for row in self.rows():
            by_key[row.key()] = row
        return list(by_key.values())

    def done_keys(self, retry_errors: bool = False) -> set[tuple[str, str, str, int, str]]:
        """Keys of the runs already recorded (failed ones too, unless ``retry_errors``)."""
        return {r.key() for r in self.latest() if r.ok or not retry_errors}

    def append(self, row: RunRow) -> None:
        """Append one row (writing the header first in a new file) and flush it to disk."""
        self.migrate()  # an older file takes the new column first; no-op otherwise
        append_record(self.path, CSV_FIELDS, row.to_csv(), _check_run_record)


def migrate_legacy_csv(
    path: str | Path, specs: Sequence[RunSpec] = (), old: Sequence[str] = LEGACY_CSV_FIELDS
) -> Path:
    """Rewrite a results CSV of an older layout ``old`` with the columns of
    :data:`CSV_FIELDS`, losing nothing: runs keyed by file stem get the ``instance_sha256``
    column, and every older row empty anytime columns (not recorded).

    The old file is first copied to ``<csv>.v1`` (``<csv>.v1.2``, ... if taken); ``.v2``
    for the layout with ``instance_sha256`` but without the anytime columns. A row
    written before content keys names its instance by the file stem only; when exactly one
    instance of the sweep about to run (``specs``) has that stem, the row is that
    instance's: it gets its hash and its name, and its run is not done again. A stem that
    several instances share (``a/X.vrp``, ``b/X.vrp``) cannot be told apart: such rows are
    kept as they were, by name, with a warning, and their runs are done again. Damaged
    records are kept byte for byte (they stay damaged, hence ignored).

    Returns
    -------
    Path
        The copy of the old file.
    """
    import shutil

    from hqts.base.atomic import atomic_write_bytes

    p = Path(path)
    data = p.read_bytes()
    version = 1 if tuple(old) == LEGACY_CSV_FIELDS else 2
    backup = _free_name(p.with_name(f"{p.name}.v{version}"))
    shutil.copy2(p, backup)
    by_stem: dict[str, set[tuple[str, str]]] = {}
    for s in specs:
        if s.sha256:
            by_stem.setdefault(Path(s.instance).stem, set()).add((s.sha256, s.name))
    out = io.BytesIO()
    out.write((",".join(CSV_FIELDS) + "\n").encode())
    for _, line, _, chunk in list(_split_records(data))[1:]:
        fields_ = _parse_record(chunk)
        if fields_ is None or len(fields_) != len(old):
            out.write(chunk)  # damaged (or blank): kept as it was
            continue
        rec = dict(zip(old, fields_, strict=True))
        # A row keyed by content keeps its key; one keyed by stem is matched to a spec.
        owners = set() if rec.get("instance_sha256") else by_stem.get(rec["instance"], set())
        if len(owners) == 1:
            rec["instance_sha256"], rec["instance"] = next(iter(owners))
        elif len(owners) > 1:
            logger.warning("%s:%d: a row of %s from before runs were keyed by content: "
                           "%d instances have that name, so its run is done again",
                           p, line, rec["instance"], len(owners))  # fmt: skip
        buf = io.StringIO()
        csv.DictWriter(buf, fieldnames=list(CSV_FIELDS), lineterminator="\n",
                       restval="").writerow(rec)  # fmt: skip
        out.write(buf.getvalue().encode("utf-8"))
    atomic_write_bytes(p, out.getvalue())
    added = ", ".join(c for c in CSV_FIELDS if c not in old)
    logger.warning("%s: added the columns %s (older rows: not recorded); "
                   "the file as it was is kept in %s", p, added, backup)  # fmt: skip
    return backup


def _free_name(path: Path) -> Path:
    """``path``, or ``path.2``, ``path.3``, ... : the first that does not exist."""
    k, candidate = 1, path
    while candidate.exists():
        k += 1
        candidate = path.with_name(f"{path.name}.{k}")
    return candidate


def read_records(path: str | Path, columns: Sequence[str] | None = None) -> list[dict[str, str]]:
    """The sound records of a CSV file (none when it does not exist).

    A damaged last record (cut by a crash) is left out; see :func:`scan_csv`.
    """
    return [rec for _, rec in scan_csv(path, columns).records]


def append_record(
    path: str | Path,
    columns: Sequence[str],
    record: dict[str, Any],
    check: RecordCheck | None = None,
) -> None:
    """Append one record to a CSV file in one write, and ``fsync`` it.

    The header is written first when the file is new. When the file does not end cleanly
    (a crash cut its last record), the damaged record is cut off first (:func:`repair_tail`)
    so that the new one starts on a line of its own.

    Raises
    ------
    InputError
        For a file whose header is not ``columns`` or that is not text.
    """
    p = Path(path)
    p.parent.mkdir(parents=True, exist_ok=True)
    if p.exists() and p.stat().st_size > 0:
        if not _ends_with_newline(p):
            repair_tail(p, scan_csv(p, columns, check))
        else:
            _check_header(p, columns)
    new = not p.exists() or p.stat().st_size == 0
    buf = io.StringIO()
    writer = csv.DictWriter(
        buf, fieldnames=list(columns), lineterminator="\n", extrasaction="ignore"
    )
    if new:
        writer.writeheader()
    writer.writerow({k: "" if v is None else v for k, v in record.items()})
    _append_bytes(p, buf.getvalue().encode("utf-8"))


def _check_header(path: Path, columns: Sequence[str]) -> None:
    """Refuse to append to a CSV with another header (reads the first line only)."""
    with path.open("rb") as fh:
        first = fh.readline()
    expected = ",".join(columns).encode("utf-8")
    if first.rstrip(b"\r\n") != expected:  # a file saved with CRLF line ends is still ours
        _check_text(path, first)
        raise InputError(
            f"the header is not that of this results file (expected {','.join(columns)}); "
            "choose another file name",
            path,
            1,
        )


def _ends_with_newline(path: Path) -> bool:
    with path.open("rb") as fh:
        fh.seek(-1, os.SEEK_END)
        return fh.read(1) == b"\n"


def _append_bytes(path: Path, data: bytes) -> None:
    """Append ``data`` with ``O_APPEND`` writes, then ``fsync``: one row, one write."""
    fd = os.open(path, os.O_WRONLY | os.O_APPEND | os.O_CREAT, 0o666)
    try:
        view = memoryview(data)
        while view:
            # A regular file takes the whole buffer at once; loop for the rare short write.
            n = os.write(fd, view)
            view = view[n:]
        os.fsync(fd)
    finally:
        os.close(fd)


def runtime_table(rows: Sequence[RunRow]) -> list[dict[str, object]]:
    """Per solver and time limit: runs, mean and max of the ``runtime_s`` column.

    Most solvers stop at the limit, so their runtime is the limit give or take model
    building; VROOM stops on its own, and this is where its real runtime shows beside the
    limit the others had. Runs that ended in an error are left out.

    Parameters
    ----------
    rows
        Rows of a results CSV (:meth:`ResultsCSV.latest`).

    Returns
    -------
    list of dict
        One record per (solver label, time limit), in the order first seen: ``solver``,
        ``time_limit``, ``runs``, ``mean_runtime_s``, ``max_runtime_s``.
    """
    groups: dict[tuple[str, float], list[float]] = {}
    for r in rows:
        if r.ok and r.runtime_s is not None:
            groups.setdefault((r.label, r.time_limit), []).append(float(r.runtime_s))
    return [
        {
            "solver": label,
            "time_limit": limit,
            "runs": len(times),
            "mean_runtime_s": sum(times) / len(times),
            "max_runtime_s": max(times),
        }
        for (label, limit), times in groups.items()
    ]
