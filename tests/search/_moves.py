"""The moves of the tabu kernel, written from their definitions on plain lists.

Codes as in :mod:`hqts.search.kernels`: 0 relocate after, 1 relocate before, 2 swap,
3 2-opt* (intra-route: reversal), 4 or-opt, 5 or-opt of three, 6 swap of two with one
(inter-route only). Positions are 1-based, as in the kernel's route arrays; ``None`` is a
move the kernel treats as void.
"""

from __future__ import annotations

Routes = tuple[list[int], ...]


def intra_move(mtype: int, r: list[int], i: int, j: int) -> list[int] | None:
    """The route after an intra-route move of the stop at 1-based ``i`` towards ``j``."""
    u, v = r[i - 1], r[j - 1]
    if mtype in (0, 1):  # relocate u after / before v
        if (mtype == 0 and j in (i - 1, i)) or (mtype == 1 and j in (i, i + 1)):
            return None
        rest = [c for c in r if c != u]
        k = rest.index(v) + (1 if mtype == 0 else 0)
        return rest[:k] + [u] + rest[k:]
    if mtype == 2:
        out = r.copy()
        out[i - 1], out[j - 1] = v, u
        return out
    if mtype == 3:  # reverse the stops after u up to v: creates the arc u -> v
        if j <= i + 1:
            return None
        return r[:i] + r[i:j][::-1] + r[j:]
    if mtype == 6:
        return None
    cnt = 2 if mtype == 4 else 3  # or-opt: u and its successor(s) after v
    if i + cnt - 1 > len(r) or i - 1 <= j <= i + cnt - 1:
        return None
    string = r[i - 1 : i - 1 + cnt]
    rest = r[: i - 1] + r[i - 1 + cnt :]
    k = rest.index(v) + 1
    return rest[:k] + string + rest[k:]


def inter_move(mtype: int, ra: list[int], i: int, rb: list[int], j: int) -> Routes | None:
    """Routes ``A`` and ``B`` after an inter-route move of ``A[i]`` towards ``B[j]`` (1-based)."""
    i, j = i - 1, j - 1
    u, rest = ra[i], ra[:i] + ra[i + 1 :]
    if mtype == 0:
        return rest, rb[: j + 1] + [u] + rb[j + 1 :]
    if mtype == 1:
        return rest, rb[:j] + [u] + rb[j:]
    if mtype == 2:
        return ra[:i] + [rb[j]] + ra[i + 1 :], rb[:j] + [u] + rb[j + 1 :]
    if mtype == 3:
        return ra[: i + 1] + rb[j:], rb[:j] + ra[i + 1 :]
    if mtype in (4, 5):
        cnt = mtype - 2
        if i + cnt > len(ra):
            return None
        return ra[:i] + ra[i + cnt :], rb[: j + 1] + ra[i : i + cnt] + rb[j + 1 :]
    if mtype == 6:
        if i + 2 > len(ra):
            return None
        return ra[:i] + [rb[j]] + ra[i + 2 :], rb[:j] + ra[i : i + 2] + rb[j + 1 :]
    return None
