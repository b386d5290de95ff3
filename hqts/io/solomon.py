"""Solomon's original text layout (``C101.txt``).

A name line, a ``VEHICLE`` block (``NUMBER CAPACITY`` header and one values line) and a
``CUSTOMER`` table with the columns ``CUST NO. XCOORD. YCOORD. DEMAND READY TIME DUE DATE
SERVICE TIME``; customer 0 is the depot. Customers are laid out by customer number, not by
row; the numbers must be exactly ``0..n``.
"""

from __future__ import annotations

from pathlib import Path

from hqts.base.errors import InstanceError
from hqts.io._common import Line, Parsed, to_float, to_int

COLUMNS = (
    "CUST NO.",
    "XCOORD.",
    "YCOORD.",
    "DEMAND",
    "READY TIME",
    "DUE DATE",
    "SERVICE TIME",
)

_Row = tuple[int, list[float], int]


def _next_line(lines: list[Line], k: int, path: Path, expected: str) -> Line:
    if k >= len(lines):
        raise InstanceError(f"the file ends before {expected}", path, lines[-1].number)
    return lines[k]


def _vehicle_block(lines: list[Line], k: int, path: Path) -> tuple[int, float]:
    """``(NUMBER, CAPACITY)`` of the VEHICLE block whose title is line ``k``."""
    header = _next_line(lines, k + 1, path, "the 'NUMBER CAPACITY' header")
    if "NUMBER" not in header.text.upper() or "CAPACITY" not in header.text.upper():
        raise InstanceError(
            f"expected the header 'NUMBER CAPACITY', found {header.text[:40]!r}",
            path,
            header.number,
            "VEHICLE",
        )
    values = _next_line(lines, k + 2, path, "the vehicle number and capacity")
    tokens = values.text.split()
    if len(tokens) != 2:
        raise InstanceError(
            f"expected 2 values (NUMBER CAPACITY), found {len(tokens)}",
            path,
            values.number,
            "VEHICLE",
        )
    vehicles = to_int(tokens[0], path, values.number, "NUMBER")
    if vehicles < 1:
        raise InstanceError(f"must be at least 1, got {vehicles}", path, values.number, "NUMBER")
    capacity = to_float(tokens[1], path, values.number, "CAPACITY")
    if capacity <= 0:
        raise InstanceError(f"must be positive, got {tokens[1]}", path, values.number, "CAPACITY")
    return vehicles, capacity


def _table_header(lines: list[Line], k: int, path: Path) -> Line:
    """Check the ``CUSTOMER`` title (line ``k``) and the column header; return the latter."""
    block = _next_line(lines, k, path, "the CUSTOMER block")
    if block.text.upper() != "CUSTOMER":
        raise InstanceError(
            f"expected 'CUSTOMER', found {block.text[:40]!r}", path, block.number, "CUSTOMER"
        )
    table = _next_line(lines, k + 1, path, "the CUSTOMER column header")
    if not table.text.upper().startswith("CUST"):
        raise InstanceError(
            "expected the column header 'CUST NO. XCOORD. YCOORD. DEMAND READY TIME "
            f"DUE DATE SERVICE TIME', found {table.text[:40]!r}",
            path,
            table.number,
            "CUSTOMER",
        )
    return table


def _customer_rows(lines: list[Line], path: Path) -> list[_Row]:
    """``(number, values, line)`` of every table row, with unique non-negative numbers."""
    rows: list[_Row] = []
    seen: dict[int, int] = {}
    for ln in lines:
        tokens = ln.text.split()
        if len(tokens) != len(COLUMNS):
            raise InstanceError(
                f"expected {len(COLUMNS)} values ({' | '.join(COLUMNS)}), found {len(tokens)}",
                path,
                ln.number,
                "CUSTOMER",
            )
        cust = to_int(tokens[0], path, ln.number, COLUMNS[0])
        if cust < 0:
            raise InstanceError(f"customer number {cust} is negative", path, ln.number, COLUMNS[0])
        if cust in seen:
            raise InstanceError(
                f"customer {cust} appears twice (first on line {seen[cust]})",
                path,
                ln.number,
                COLUMNS[0],
            )
        seen[cust] = ln.number
        vals = [
            to_float(t, path, ln.number, col)
            for t, col in zip(tokens[1:], COLUMNS[1:], strict=True)
        ]
        rows.append((cust, vals, ln.number))
    return rows


def _check_numbers(rows: list[_Row], table: Line, path: Path) -> None:
    """The customer numbers are exactly ``0..n``."""
    if not rows:
        raise InstanceError("the CUSTOMER table has no rows", path, table.number, "CUSTOMER")
    numbers = {r[0] for r in rows}
    if 0 not in numbers:
        raise InstanceError("no depot: the table has no customer 0", path, table.number, COLUMNS[0])
    n = len(rows) - 1
    missing = [c for c in range(n + 1) if c not in numbers][:5]
    if missing:
        raise InstanceError(
            f"customer numbers must run 0..{n} without gaps; missing "
            f"{', '.join(map(str, missing))}",
            path,
            table.number,
            COLUMNS[0],
        )


def parse_solomon(lines: list[Line], path: Path) -> Parsed:
    """Parse the numbered lines of a Solomon ``.txt`` file."""
    ups = [ln.text.upper() for ln in lines]
    if "VEHICLE" not in ups:
        raise InstanceError("missing VEHICLE block", path, None, "VEHICLE")
    k = ups.index("VEHICLE")
    name = lines[0].text if k > 0 else path.stem
    vehicles, capacity = _vehicle_block(lines, k, path)
    table = _table_header(lines, k + 3, path)
    rows = _customer_rows(lines[k + 5 :], path)
    _check_numbers(rows, table, path)
    ordered = sorted(rows, key=lambda r: r[0])
    row_lines: list[int | None] = [r[2] for r in ordered]
    return Parsed(
        name=name,
        coords=[(r[1][0], r[1][1]) for r in ordered],
        demand=[r[1][2] for r in ordered],
        ready=[r[1][3] for r in ordered],
        due=[r[1][4] for r in ordered],
        service=[r[1][5] for r in ordered],
        capacity=capacity,
        num_vehicles=vehicles,
        labels=[f"customer {r[0]}" if r[0] else "the depot (customer 0)" for r in ordered],
        lines={c: list(row_lines) for c in ("coord", "demand", "window", "service")},
        fields={
            "coord": "XCOORD./YCOORD.",
            "demand": "DEMAND",
            "window": "DUE DATE",
            "service": "SERVICE TIME",
        },
    )
