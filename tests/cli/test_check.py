"""``hqts check`` against a plain re-simulation, on random solutions in random valid layouts."""

from __future__ import annotations

import contextlib
import io
import re
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from hqts.cli import main
from hqts.model.generator import generate_instance
from tests._layouts import Plain, from_arrays, simulate, sol_text, vrplib_text

_TOTAL = re.compile(r"^Total distance (\S+)  routes", re.MULTILINE)


def _plain(n: int, seed: int, kind: str) -> tuple[Plain, list[list[int]]]:
    gen = generate_instance(n, kind=kind, rng=np.random.default_rng(seed))  # type: ignore[arg-type]
    i = gen.instance
    plain = from_arrays(i.name, i.coords, i.demand, i.ready, i.due, i.service, i.capacity,
                        i.num_vehicles)  # fmt: skip
    return plain, [list(r) for r in gen.plan]


@st.composite
def cases(draw: st.DrawFn) -> tuple[Plain, list[list[int]], bytes]:
    """An instance, a solution (the feasible plan, or a random one) and its file."""
    n = draw(st.integers(1, 12))
    plain, plan = _plain(
        n, draw(st.integers(0, 10_000)), draw(st.sampled_from(["random", "clustered", "mixed"]))
    )
    if draw(st.booleans()):
        routes = plan
    else:
        order = draw(st.permutations(list(range(1, n + 1))))
        # Sometimes drop or repeat a customer: the checker must notice.
        edit = draw(st.sampled_from(["none", "none", "drop", "repeat"]))
        if edit == "drop" and len(order) > 1:
            order = order[1:]
        elif edit == "repeat":
            order = [*order, order[0]]
        cuts = sorted(draw(st.lists(st.integers(0, len(order)), max_size=6)))
        routes = [order[a:b] for a, b in zip([0, *cuts], [*cuts, len(order)], strict=True)]
        routes = [r for r in routes if r] or [order]
    routes = draw(st.permutations(routes))  # shuffled route order
    labels = draw(
        st.one_of(
            st.just(list(range(1, len(routes) + 1))),
            st.permutations(list(range(1, len(routes) + 1))),
            st.lists(st.integers(1, 500), min_size=len(routes), max_size=len(routes), unique=True),
        )
    )
    data = sol_text(routes, labels, bom=draw(st.booleans()), crlf=draw(st.booleans()),
                    cost=draw(st.one_of(st.none(), st.just(1.5))))  # fmt: skip
    return plain, [list(r) for r in routes], data


@settings(
    max_examples=60, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture]
)
@given(case=cases())
def test_check_agrees_with_a_plain_resimulation(
    case: tuple[Plain, list[list[int]], bytes], tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    plain, routes, data = case
    vrp, sol = tmp_path / "i.vrp", tmp_path / "s.sol"
    vrp.write_text(vrplib_text(plain))
    sol.write_bytes(data)
    capsys.readouterr()
    rc = main(["check", str(vrp), str(sol), "--summary"])
    out = capsys.readouterr().out
    want = simulate(plain, routes)
    assert rc == (0 if want.feasible else 1), out
    m = _TOTAL.search(out)
    assert m is not None, out
    assert float(m.group(1)) == want.tenths / 10


def test_route_option_prints_the_route_labelled_k_only(tmp_path: Path) -> None:
    from hqts.io import read_instance
    from hqts.model.generator import demo_instance_path
    from hqts.pipeline.solver import solve
    from hqts.pipeline.stop import MaxIterations

    inst = read_instance(demo_instance_path())
    routes = solve(inst, MaxIterations(200), seed=1).routes
    # Labels in another order than the lines: "Route #K" names the route, not its line.
    sol = tmp_path / "demo.sol"
    lines = [f"Route #{len(routes) - k}: {' '.join(map(str, r))}\n" for k, r in enumerate(routes)]
    sol.write_text("".join(lines))
    buf = io.StringIO()
    with contextlib.redirect_stdout(buf):
        rc = main(["check", str(demo_instance_path()), str(sol), "--route", "1"])
    text = buf.getvalue()
    assert rc == 0
    last = routes[-1]  # labelled Route #1
    assert text.count("Route #") == 1 and f"Route #1: {len(last)} stops" in text
    assert main(["check", str(demo_instance_path()), str(sol), "--route", "99"]) == 2
