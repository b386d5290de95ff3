"""Compiled kernels of the assignment-phase tabu search (paper §IV, assignment phase).

The search state lives in flat numpy arrays so that numba can evaluate every move of the
granular neighbourhood in constant time with the segment algebra of
:mod:`hqts.search.segments`:

``routes[r, 0..len+1]``
    node sequence of route slot ``r``, depot (0) at both ends.
``rlen[r]``
    number of customers on route ``r``.
``route_of[c]``, ``pos_of[c]``
    where customer ``c`` is.
``fw[r, p]``, ``bw[r, p]``
    segment data of the prefix ``routes[r, 0..p]`` and of the suffix ``routes[r, p..len+1]``.

Moves (``u`` at position ``i`` of route ``A``; ``v`` at ``j`` of route ``B``); the
neighbourhood is granular: only pairs where ``v`` is among the nearest neighbours of ``u``.

====  ==================  =====================================================
code  name                effect
====  ==================  =====================================================
0     relocate-after      ``u`` moves right after ``v``
1     relocate-before     ``u`` moves right before ``v``
2     swap                ``u`` and ``v`` exchange places
3     2-opt*              ``A[..u] + B[v..]`` and ``B[..v-1] + A[u+1..]`` (inter-route)
                          or the reversal of ``A[i+1..j]`` (intra-route 2-opt)
4     or-opt-after        ``u`` and its successor move right after ``v``
5     relocate-empty      ``u`` opens an empty route ``v`` (``v`` is a route slot)
====  ==================  =====================================================

Infeasible solutions are allowed and penalized (capacity excess times ``alpha``, time warp
times ``beta``), with weights adapted every iteration as in Cordeau, Laporte and Mercier's
unified tabu search (2001); attributes are (customer, route) pairs.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from hqts.search.segments import merge

_EPS = 1e-7
_INF = 1e300


@njit(cache=True)
def update_route(r, routes, rlen, route_of, pos_of, fw, bw, dist, ready, due, service, demand):
    """Recompute the prefix/suffix segment data and positions of route ``r``."""
    m = rlen[r] + 2
    a = routes[r, 0]
    fw[r, 0, 0] = service[a]
    fw[r, 0, 1] = 0.0
    fw[r, 0, 2] = ready[a]
    fw[r, 0, 3] = due[a]
    fw[r, 0, 4] = 0.0
    fw[r, 0, 5] = demand[a]
    for p in range(1, m):
        b = routes[r, p]
        prev = routes[r, p - 1]
        s = merge(
            fw[r, p - 1, 0], fw[r, p - 1, 1], fw[r, p - 1, 2],
            fw[r, p - 1, 3], fw[r, p - 1, 4], fw[r, p - 1, 5],
            service[b], 0.0, ready[b], due[b], 0.0, demand[b],
            dist[prev, b],
        )  # fmt: skip
        for k in range(6):
            fw[r, p, k] = s[k]
    z = routes[r, m - 1]
    bw[r, m - 1, 0] = service[z]
    bw[r, m - 1, 1] = 0.0
    bw[r, m - 1, 2] = ready[z]
    bw[r, m - 1, 3] = due[z]
    bw[r, m - 1, 4] = 0.0
    bw[r, m - 1, 5] = demand[z]
    for p in range(m - 2, -1, -1):
        a = routes[r, p]
        nxt = routes[r, p + 1]
        s = merge(
            service[a], 0.0, ready[a], due[a], 0.0, demand[a],
            bw[r, p + 1, 0], bw[r, p + 1, 1], bw[r, p + 1, 2],
            bw[r, p + 1, 3], bw[r, p + 1, 4], bw[r, p + 1, 5],
            dist[a, nxt],
        )  # fmt: skip
        for k in range(6):
            bw[r, p, k] = s[k]
    for p in range(1, m - 1):
        c = routes[r, p]
        route_of[c] = r
        pos_of[c] = p


@njit(cache=True)
def _pen(s, alpha, beta, cap):
    return s[4] + alpha * max(0.0, s[5] - cap) + beta * s[1]


@njit(cache=True, inline="always")
def _fw(fw, r, p):
    return (fw[r, p, 0], fw[r, p, 1], fw[r, p, 2], fw[r, p, 3], fw[r, p, 4], fw[r, p, 5])


@njit(cache=True, inline="always")
def _bw(bw, r, p):
    return (bw[r, p, 0], bw[r, p, 1], bw[r, p, 2], bw[r, p, 3], bw[r, p, 4], bw[r, p, 5])


@njit(cache=True, inline="always")
def _cat(s1, s2, travel):
    return merge(
        s1[0], s1[1], s1[2], s1[3], s1[4], s1[5], s2[0], s2[1], s2[2], s2[3], s2[4], s2[5], travel
    )


@njit(cache=True, inline="always")
def _node(i, ready, due, service, demand):
    return (service[i], 0.0, ready[i], due[i], 0.0, demand[i])


@njit(cache=True)
def _seq_with_middle(r, lo, hi, mid, nmid, routes, fw, bw, dist, ready, due, service, demand):
    """Segment of route ``r`` with positions ``lo..hi`` replaced by ``mid[0:nmid]``."""
    s = _fw(fw, r, lo - 1)
    prev = routes[r, lo - 1]
    for k in range(nmid):
        b = mid[k]
        s = _cat(s, _node(b, ready, due, service, demand), dist[prev, b])
        prev = b
    nxt = routes[r, hi + 1]
    return _cat(s, _bw(bw, r, hi + 1), dist[prev, nxt])


@njit(cache=True)
def _intra_sequence(mtype, r, i, j, routes, rlen, out):
    """Write the new customer order of route ``r`` after an intra-route move into ``out``.

    Returns ``(lo, hi, nmid)``: positions ``lo..hi`` of the old route are replaced by
    ``out[0:nmid]``; ``nmid == -1`` when the move is void.
    """
    if mtype == 0:  # u (at i) right after v (at j)
        if j == i - 1 or j == i:
            return 0, 0, -1
        if i < j:
            n = 0
            for p in range(i + 1, j + 1):
                out[n] = routes[r, p]
                n += 1
            out[n] = routes[r, i]
            return i, j, n + 1
        out[0] = routes[r, i]
        n = 1
        for p in range(j + 1, i):
            out[n] = routes[r, p]
            n += 1
        return j + 1, i, n
    if mtype == 1:  # u right before v
        if j == i + 1 or j == i:
            return 0, 0, -1
        if i < j:
            n = 0
            for p in range(i + 1, j):
                out[n] = routes[r, p]
                n += 1
            out[n] = routes[r, i]
            return i, j - 1, n + 1
        out[0] = routes[r, i]
        n = 1
        for p in range(j, i):
            out[n] = routes[r, p]
            n += 1
        return j, i, n
    if mtype == 2:  # swap
        lo = min(i, j)
        hi = max(i, j)
        n = 0
        for p in range(lo, hi + 1):
            out[n] = routes[r, p]
            n += 1
        out[0] = routes[r, hi]
        out[n - 1] = routes[r, lo]
        return lo, hi, n
    if mtype == 3:  # 2-opt: reverse positions i+1..j (creates arc u -> v)
        if j <= i + 1:
            return 0, 0, -1
        n = 0
        for p in range(j, i, -1):
            out[n] = routes[r, p]
            n += 1
        return i + 1, j, n
    if mtype == 4:  # or-opt: u and its successor right after v
        if i + 1 > rlen[r]:
            return 0, 0, -1
        if j == i or j == i + 1 or j == i - 1:
            return 0, 0, -1
        if i < j:
            n = 0
            for p in range(i + 2, j + 1):
                out[n] = routes[r, p]
                n += 1
            out[n] = routes[r, i]
            out[n + 1] = routes[r, i + 1]
            return i, j, n + 2
        out[0] = routes[r, i]
        out[1] = routes[r, i + 1]
        n = 2
        for p in range(j + 1, i):
            out[n] = routes[r, p]
            n += 1
        return j + 1, i + 1, n
    return 0, 0, -1


@njit(cache=True, inline="always")
def _inter_segments(
    mtype, a, i, b, j, u, nu, rem1, pair, rem2, routes, rlen, fw, bw, dist, ready, due, service,
    demand,
):  # fmt: skip
    """New segments of routes ``a`` and ``b`` after an inter-route move (O(1)).

    ``nu`` is ``u``'s own segment, ``rem1`` route ``a`` without ``u``, and ``pair`` and
    ``rem2`` the segment of ``u`` and its successor and route ``a`` without both (when
    ``u`` has a successor): they depend on ``u`` only, so the caller computes them once
    for all of ``u``'s neighbours.
    """
    v = routes[b, j]
    if mtype == 0:  # u after v
        sb = _cat(_cat(_fw(fw, b, j), nu, dist[v, u]), _bw(bw, b, j + 1), dist[u, routes[b, j + 1]])
        return True, rem1, sb
    if mtype == 1:  # u before v
        sb = _cat(_cat(_fw(fw, b, j - 1), nu, dist[routes[b, j - 1], u]), _bw(bw, b, j), dist[u, v])
        return True, rem1, sb
    if mtype == 2:  # swap
        nv = _node(v, ready, due, service, demand)
        pa = routes[a, i - 1]
        qa = routes[a, i + 1]
        pb = routes[b, j - 1]
        qb = routes[b, j + 1]
        sa = _cat(_cat(_fw(fw, a, i - 1), nv, dist[pa, v]), _bw(bw, a, i + 1), dist[v, qa])
        sb = _cat(_cat(_fw(fw, b, j - 1), nu, dist[pb, u]), _bw(bw, b, j + 1), dist[u, qb])
        return True, sa, sb
    if mtype == 3:  # 2-opt*: A[..u] + B[v..], B[..v-1] + A[u+1..]
        sa = _cat(_fw(fw, a, i), _bw(bw, b, j), dist[u, v])
        sb = _cat(_fw(fw, b, j - 1), _bw(bw, a, i + 1), dist[routes[b, j - 1], routes[a, i + 1]])
        return True, sa, sb
    if mtype == 4:  # u, succ(u) after v
        if i + 1 > rlen[a]:
            return False, nu, nu
        x = routes[a, i + 1]
        sb = _cat(
            _cat(_fw(fw, b, j), pair, dist[v, u]), _bw(bw, b, j + 1), dist[x, routes[b, j + 1]]
        )
        return True, rem2, sb
    return False, nu, nu


@njit(cache=True)
def _copy_routes(routes, rlen, dst_routes, dst_rlen):
    """Copy the node sequences (only; not the segment data) of every route slot."""
    for r in range(routes.shape[0]):
        dst_rlen[r] = rlen[r]
        for p in range(rlen[r] + 2):
            dst_routes[r, p] = routes[r, p]


@njit(cache=True)
def tabu_iterations(
    n_iters,
    it0,
    routes,
    rlen,
    route_of,
    pos_of,
    fw,
    bw,
    best_routes,
    best_rlen,
    best_cost,
    walk_routes,
    walk_rlen,
    tabu,
    freq,
    moves,
    params,
    tenure_draws,
    nbrs,
    dist,
    ready,
    due,
    service,
    demand,
    cap,
    max_routes_used,
    last_improvement,
    restart_after,
):
    """Run up to ``n_iters`` tabu-search iterations on the state arrays, in place.

    The kernel stops early at the iteration where a restart is due (``restart_after``
    iterations without a new best) or where no move is admissible, so that restarts happen
    at the same iteration however the caller splits a run into chunks: a run is a function
    of its seed and iteration count only.

    Parameters
    ----------
    n_iters
        Iterations to run.
    it0
        Global number of the first iteration (tabu and frequency memories use it).
    best_routes, best_rlen, best_cost
        Best feasible solution so far (``best_cost[0]`` its distance, ``inf`` when none);
        updated in place.
    walk_routes, walk_rlen
        Best feasible solution since the last restart (``best_cost[1]`` its distance): the
        candidate that the restart's acceptance test may continue from.
    tabu
        ``(N, R)``: iteration until which customer ``c`` may not be put in route ``r``.
    freq
        ``(N, R)``: how often ``c`` was put in ``r`` (long-term diversification memory).
    moves
        ``(4, N, K+1, 6)`` scratch memory of move deltas (distance, capacity excess, time
        warp, valid flag), kept between iterations so that only moves touching a changed
        route are re-evaluated (move codes: see the module docstring).
    params
        ``[alpha, beta, delta, lambda_div, n_sqrt_m_scale]``; ``alpha`` and ``beta`` (the
        penalty weights) are updated in place.
    tenure_draws
        Pre-drawn tabu tenures of iterations ``it0, it0 + 1, ...`` (see
        ``TabuEngine._tenures``), so that the kernel needs no random state of its own.
    nbrs
        ``(N, K)`` granular neighbour lists.
    max_routes_used
        Slot limit: the number of vehicles.
    last_improvement
        Global number of the iteration of the last new best (or of the last restart).
    restart_after
        Iterations without a new best after which the kernel returns for a restart.

    Returns
    -------
    improvements : int
        Number of iterations in which the best feasible solution improved.
    steps : int
        Iterations run (fewer than ``n_iters`` when a restart is due or no move is
        admissible).
    last_improvement : int
        Updated global number of the iteration of the last new best; when no move is
        admissible, ``restart_after`` iterations before the current one, so that the caller
        restarts.
    """
    R = routes.shape[0]
    n_nodes = dist.shape[0]
    K = nbrs.shape[1]
    scratch = np.empty(routes.shape[1], dtype=np.int64)
    improvements = 0
    alpha = params[0]
    beta = params[1]
    delta_w = params[2]
    lam = params[3]
    divscale = params[4]

    n_mt = 6
    mv_dc = moves[0]
    mv_dex = moves[1]
    mv_dtw = moves[2]
    mv_ok = moves[3]
    dirty = np.ones(R, dtype=np.bool_)
    steps = 0
    for step in range(n_iters):
        it = it0 + step
        steps = step + 1
        # Totals of the current solution.
        tot_c = 0.0
        tot_ex = 0.0
        tot_tw = 0.0
        empty = -1
        for r in range(R):
            m = rlen[r] + 1
            tot_c += fw[r, m, 4]
            tot_ex += max(0.0, fw[r, m, 5] - cap)
            tot_tw += fw[r, m, 1]
            if rlen[r] == 0 and empty < 0:
                empty = r

        # Phase 1: re-evaluate the moves that touch a route changed by the last move. The
        # cached (distance, excess, warp) deltas of all other moves are still exact; only
        # their weighting changes, which phase 2 applies.
        for u in range(1, n_nodes):
            a = route_of[u]
            i = pos_of[u]
            ma = rlen[a] + 1
            sa_old = _fw(fw, a, ma)
            ex_a = max(0.0, sa_old[5] - cap)
            # Pieces of route a that every neighbour's relocation of u shares.
            nu = _node(u, ready, due, service, demand)
            rem1 = _cat(
                _fw(fw, a, i - 1), _bw(bw, a, i + 1), dist[routes[a, i - 1], routes[a, i + 1]]
            )
            pair = nu
            rem2 = nu
            if i + 1 <= rlen[a]:
                x = routes[a, i + 1]
                pair = _cat(nu, _node(x, ready, due, service, demand), dist[u, x])
                rem2 = _cat(
                    _fw(fw, a, i - 1), _bw(bw, a, i + 2), dist[routes[a, i - 1], routes[a, i + 2]]
                )
            for kk in range(K + 1):
                if kk < K:
                    v = nbrs[u, kk]
                    b = route_of[v]
                    j = pos_of[v]
                    if not (dirty[a] or dirty[b]):
                        continue
                else:
                    for mtype in range(n_mt):
                        mv_ok[u, kk, mtype] = 0
                    if empty < 0 or rlen[a] == 1:
                        continue
                    b = empty
                    j = 0
                for mtype in range(n_mt):
                    mv_ok[u, kk, mtype] = 0
                if b == a:
                    for mtype in range(5):
                        lo, hi, nmid = _intra_sequence(mtype, a, i, j, routes, rlen, scratch)
                        if nmid < 0:
                            continue
                        s = _seq_with_middle(
                            a, lo, hi, scratch, nmid, routes, fw, bw, dist, ready, due, service,
                            demand,
                        )  # fmt: skip
                        mv_ok[u, kk, mtype] = 1
                        mv_dc[u, kk, mtype] = s[4] - sa_old[4]
                        mv_dex[u, kk, mtype] = max(0.0, s[5] - cap) - ex_a
                        mv_dtw[u, kk, mtype] = s[1] - sa_old[1]
                    continue
                mb = rlen[b] + 1
                sb_old = _fw(fw, b, mb)
                ex_ab = ex_a + max(0.0, sb_old[5] - cap)
                for mtype in range(n_mt):
                    if kk == K:
                        if mtype != 5:
                            continue
                        na = rem1
                        nb = _cat(
                            _cat(_node(0, ready, due, service, demand),
                                 _node(u, ready, due, service, demand), dist[0, u]),
                            _node(0, ready, due, service, demand), dist[u, 0],
                        )  # fmt: skip
                        ok = True
                    else:
                        if mtype == 5:
                            continue
                        ok, na, nb = _inter_segments(
                            mtype, a, i, b, j, u, nu, rem1, pair, rem2, routes, rlen, fw, bw,
                            dist, ready, due, service, demand,
                        )  # fmt: skip
                    if not ok:
                        continue
                    mv_ok[u, kk, mtype] = 1
                    mv_dc[u, kk, mtype] = na[4] + nb[4] - sa_old[4] - sb_old[4]
                    mv_dex[u, kk, mtype] = max(0.0, na[5] - cap) + max(0.0, nb[5] - cap) - ex_ab
                    mv_dtw[u, kk, mtype] = na[1] + nb[1] - sa_old[1] - sb_old[1]

        # Phase 2: choose the best admissible move under the current weights.
        best_val = _INF
        bm = -1
        bu = -1
        bv = -1
        div_base = lam * tot_c * divscale / (it + 1.0)
        for u in range(1, n_nodes):
            a = route_of[u]
            for kk in range(K + 1):
                if kk < K:
                    v = nbrs[u, kk]
                    b = route_of[v]
                else:
                    v = empty
                    b = empty
                for mtype in range(n_mt):
                    if mv_ok[u, kk, mtype] == 0:
                        continue
                    dc = mv_dc[u, kk, mtype]
                    dex = mv_dex[u, kk, mtype]
                    dtw = mv_dtw[u, kk, mtype]
                    d = dc + alpha * dex + beta * dtw
                    if d >= best_val:
                        continue  # the diversification term only adds: it cannot win
                    feas = tot_ex + dex <= _EPS and tot_tw + dtw <= _EPS
                    aspired = feas and tot_c + dc < best_cost[0] - _EPS
                    if b == a:
                        if tabu[u, a] > it and not aspired:
                            continue
                    else:
                        if mtype == 2:
                            is_tabu = tabu[u, b] > it or tabu[v, a] > it
                            fr = freq[u, b] + freq[v, a]
                        elif mtype == 3:
                            x = routes[a, pos_of[u] + 1]
                            is_tabu = tabu[v, a] > it or (x != 0 and tabu[x, b] > it)
                            fr = freq[v, a] + (freq[x, b] if x != 0 else 0.0)
                        else:
                            is_tabu = tabu[u, b] > it
                            fr = freq[u, b]
                        if is_tabu and not aspired:
                            continue
                        if d >= 0.0 and not aspired:
                            d += div_base * fr
                    if d < best_val:
                        best_val = d
                        bm = mtype
                        bu = u
                        bv = v

        if bm < 0:
            # Stuck (every move tabu or void): end the chunk here; the caller restarts.
            params[0] = alpha
            params[1] = beta
            return improvements, steps, it - restart_after
        # Apply the chosen move.
        a = route_of[bu]
        i = pos_of[bu]
        tenure = tenure_draws[step]
        if bm == 5:
            b = bv
            j = 0
        else:
            b = route_of[bv]
            j = pos_of[bv]
        if a == b:
            lo, hi, nmid = _intra_sequence(bm, a, i, j, routes, rlen, scratch)
            for k in range(nmid):
                routes[a, lo + k] = scratch[k]
            tabu[bu, a] = it + max(1, tenure // 2)
            update_route(
                a, routes, rlen, route_of, pos_of, fw, bw, dist, ready, due, service, demand
            )
        else:
            la = rlen[a]
            lb = rlen[b]
            newa = np.empty(la + lb + 2, dtype=np.int64)
            newb = np.empty(la + lb + 2, dtype=np.int64)
            na_ = 0
            nb_ = 0
            if bm == 0 or bm == 1 or bm == 5 or bm == 4:
                cnt = 2 if bm == 4 else 1
                for p in range(0, la + 2):
                    if p < i or p >= i + cnt:
                        newa[na_] = routes[a, p]
                        na_ += 1
                ins = j + 1 if (bm == 0 or bm == 4) else (j if bm == 1 else 1)
                for p in range(0, lb + 2):
                    if p == ins:
                        for t in range(cnt):
                            newb[nb_] = routes[a, i + t]
                            nb_ += 1
                    newb[nb_] = routes[b, p]
                    nb_ += 1
                for t in range(cnt):
                    c = routes[a, i + t]
                    tabu[c, a] = it + tenure
                    freq[c, b] += 1.0
            elif bm == 2:
                v = routes[b, j]
                for p in range(0, la + 2):
                    newa[na_] = v if p == i else routes[a, p]
                    na_ += 1
                for p in range(0, lb + 2):
                    newb[nb_] = bu if p == j else routes[b, p]
                    nb_ += 1
                tabu[bu, a] = it + tenure
                tabu[v, b] = it + tenure
                freq[bu, b] += 1.0
                freq[v, a] += 1.0
            else:  # 2-opt*
                x = routes[a, i + 1]
                v = routes[b, j]
                for p in range(0, i + 1):
                    newa[na_] = routes[a, p]
                    na_ += 1
                for p in range(j, lb + 2):
                    newa[na_] = routes[b, p]
                    na_ += 1
                for p in range(0, j):
                    newb[nb_] = routes[b, p]
                    nb_ += 1
                for p in range(i + 1, la + 2):
                    newb[nb_] = routes[a, p]
                    nb_ += 1
                if x != 0:
                    tabu[x, a] = it + tenure
                    freq[x, b] += 1.0
                tabu[v, b] = it + tenure
                freq[v, a] += 1.0
            for p in range(na_):
                routes[a, p] = newa[p]
            rlen[a] = na_ - 2
            for p in range(nb_):
                routes[b, p] = newb[p]
            rlen[b] = nb_ - 2
            update_route(
                a, routes, rlen, route_of, pos_of, fw, bw, dist, ready, due, service, demand
            )
            update_route(
                b, routes, rlen, route_of, pos_of, fw, bw, dist, ready, due, service, demand
            )

        dirty[:] = False
        dirty[a] = True
        dirty[b] = True
        # New totals; best-solution and penalty-weight updates.
        tot_c = 0.0
        tot_ex = 0.0
        tot_tw = 0.0
        used = 0
        for r in range(R):
            m = rlen[r] + 1
            tot_c += fw[r, m, 4]
            tot_ex += max(0.0, fw[r, m, 5] - cap)
            tot_tw += fw[r, m, 1]
            if rlen[r] > 0:
                used += 1
        if tot_ex <= _EPS and tot_tw <= _EPS and used <= max_routes_used:
            if tot_c < best_cost[1] - _EPS:
                best_cost[1] = tot_c
                _copy_routes(routes, rlen, walk_routes, walk_rlen)
            if tot_c < best_cost[0] - _EPS:
                best_cost[0] = tot_c
                _copy_routes(routes, rlen, best_routes, best_rlen)
                improvements += 1
                last_improvement = it
        if tot_ex > _EPS:
            alpha = min(alpha * (1.0 + delta_w), 1e4)
        else:
            alpha = max(alpha / (1.0 + delta_w), 1e-2)
        if tot_tw > _EPS:
            beta = min(beta * (1.0 + delta_w), 1e4)
        else:
            beta = max(beta / (1.0 + delta_w), 1e-2)
        if it - last_improvement >= restart_after:
            break
    params[0] = alpha
    params[1] = beta
    return improvements, steps, last_improvement
