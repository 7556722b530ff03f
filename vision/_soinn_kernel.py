"""The LB-SOINN's per-input learning loop and its prediction pass, compiled (numba).

One :func:`learn_chunk` call learns a chunk of inputs against the network's arrays, in
place; the rules are those of :mod:`vision.soinn` (its docstring explains them and their
sources), this module only makes them fast: per input the work is a few passes over the
chunk row, and O(degree x d) for thresholds and moves, with no interpreter overhead in
between (measured: about 2.5x the learning rate of the same rules in NumPy). Python keeps the
periodic passes (load balancing, denoising), persistence and the GEMMs. Compiled on
first use (about 10 s) and cached by numba next to this file.

Arithmetic: a dot product of two nodes is always :func:`_dot`, so the shortcuts (probes,
the triangle filter) reach exactly the decision the plain definition would, which
``plain=True`` computes and the tests compare against.

The network's arrays (node capacity already >= n + chunk length):
``W`` (cap, d) f4, ``sq`` (cap,) f4 squared norms, ``label`` (cap,) i4, ``wins``,
``points``, ``sum_eu``, ``sum_co`` (cap,) f8, ``won`` (cap,) bool, ``fresh`` (cap,) i8
(chunk row a node still sits on, -1 if none), ``nbr``/``age`` (cap, K) i4 and ``deg``
(cap,) i4 (the first ``deg[i]`` slots of row i are node i's neighbours and the edges'
ages, each edge stored at both ends), ``bounds`` f8 [EU_min, EU_max, CO_min, CO_max]
(+inf/-inf before any pair). The chunk's arrays: see :func:`learn_chunk` and
``vision.soinn._Chunk``.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

# learn_chunk's status: the chunk is done, or the input at the returned index needs an
# edge at a node whose neighbour rows are full (grow K and call again from there)
DONE = 0
NEED_DEGREE = 1

_SLACK = 1e-5  # relative safety margin of the triangle filters (float32 chunk distances)
_ROUNDING = 2.0**-22  # a float32 update's rounding, twice over, added to an approximate product's error bound


@njit(cache=True, fastmath=True)
def _dot(a, b):
    """Dot product of two float32 vectors, float32 accumulation (vectorised: the
    reordering that fastmath allows is the same at every call, as BLAS's is)."""
    s = np.float32(0.0)
    for k in range(a.shape[0]):
        s += a[k] * b[k]
    return float(s)


@njit(cache=True)
def _eu_co(dot, sq_a, sq_b):
    """EU and CO from a dot product and squared norms (a zero vector: CO 1)."""
    eu = math.sqrt(max(sq_a + sq_b - 2.0 * dot, 0.0))
    return eu, 1.0 - dot / max(math.sqrt(sq_a * sq_b), 1e-30)


@njit(cache=True)
def _pair(W, sq, p, q):
    return _eu_co(_dot(W[p], W[q]), float(sq[p]), float(sq[q]))


@njit(cache=True)
def mix(bounds, alpha):
    """Eq. (3) as ``D = a EU + b CO + c`` (the bounds are 0 before any pair exists)."""
    if bounds[0] <= bounds[1]:
        eu_lo, eu_hi, co_lo, co_hi = bounds[0], bounds[1], bounds[2], bounds[3]
    else:
        eu_lo = eu_hi = co_lo = co_hi = 0.0
    a = alpha / (1.0 + eu_hi - eu_lo)
    b = (1.0 - alpha) / (1.0 + co_hi - co_lo)
    return a, b, -a * eu_lo - b * co_lo


@njit(cache=True)
def _fold(bounds, eu, co):
    if eu < bounds[0]:
        bounds[0] = eu
    if eu > bounds[1]:
        bounds[1] = eu
    if co < bounds[2]:
        bounds[2] = co
    if co > bounds[3]:
        bounds[3] = co


@njit(cache=True)
def slot(nbr, deg, i, j):
    """Slot of j among i's neighbours, -1 if they are not joined."""
    for s in range(deg[i]):
        if nbr[i, s] == j:
            return s
    return -1


@njit(cache=True)
def unlink(nbr, age, deg, i, j):
    """Remove j from i's neighbours (the last slot takes its place)."""
    s = slot(nbr, deg, i, j)
    last = deg[i] - 1
    nbr[i, s] = nbr[i, last]
    age[i, s] = age[i, last]
    deg[i] = last


@njit(cache=True)
def _beyond(dist, node, other, W, sq, nbr, deg, fresh, n, P, G, X, sqx, invx, invn, R, a, b, plain):
    """Whether input ``i``, at D ``dist`` from ``node``, is beyond the node's similarity
    threshold: its largest D to a neighbour or, isolated, its smallest D to any node
    (D's constant left out on both sides). ``other`` is the other winner; ``R`` the
    input's row of distances and their bounds (see :func:`_fill`)."""
    if deg[node] > 0:
        worst = -np.inf
        for s in range(deg[node]):
            eu, co = _pair(W, sq, node, nbr[node, s])
            worst = max(worst, a * eu + b * co)
        return dist > worst
    row = fresh[node]
    if row >= 0:  # the node still sits on a chunk input: its distances are known
        return dist > _nearest_in_row(W, X, P, G, sqx, invx, sq, invn, row, node, n, a, b)
    if plain:
        nearest = np.inf
        for j in range(n):
            if j != node:
                eu, co = _pair(W, sq, node, j)
                nearest = min(nearest, a * eu + b * co)
        return dist > nearest
    # Probes first: the other winner and its neighbours are likely near.
    if other != node:
        eu, co = _pair(W, sq, node, other)
        if a * eu + b * co < dist:
            return True
        for s in range(deg[other]):
            k = nbr[other, s]
            if k != node:
                eu, co = _pair(W, sq, node, k)
                if a * eu + b * co < dist:
                    return True
    # Then every node the triangle inequality through the input cannot rule out:
    # EU(node, j) >= EU(x, j) - EU(x, node), the same for the chordal distance
    # sqrt(2 CO) of the unit vectors, so D(node, j) >= a lo_eu + b lo_ch^2 / 2 (with the
    # lower bounds of the input's distances to j where its row is approximate).
    eu_n = R[0, node]
    ch_n = math.sqrt(max(2.0 * R[1, node], 0.0))
    limit = dist * (1.0 + _SLACK) + _SLACK
    for j in range(n):
        if j == node:
            continue
        lo_eu = max(R[2, j] - eu_n, 0.0)
        lo_ch = max(math.sqrt(max(2.0 * R[4, j], 0.0)) - ch_n, 0.0)
        if a * lo_eu + 0.5 * b * lo_ch * lo_ch <= limit:
            eu, co = _pair(W, sq, node, j)
            if a * eu + b * co < dist:
                return True
    return False


@njit(cache=True)
def _entry(P, G, sqx, invx, sq, invn, r, j):
    """EU and CO of chunk input r and node j from their dot product in ``P``, and bounds
    on both from the product's error bound in ``G`` (0: exact): (eu, co, eu_lo, eu_hi,
    co_lo, co_hi)."""
    p = float(P[r, j])
    e = float(G[r, j])
    s = float(sqx[r]) + float(sq[j])
    inv = float(invx[r]) * invn[j]
    eu = math.sqrt(max(s - 2.0 * p, 0.0))
    co = 1.0 - p * inv
    if e == 0.0:
        return eu, co, eu, eu, co, co
    return (eu, co, math.sqrt(max(s - 2.0 * (p + e), 0.0)), math.sqrt(max(s - 2.0 * (p - e), 0.0)),
            1.0 - (p + e) * inv, 1.0 - (p - e) * inv)


@njit(cache=True)
def _fill(R, P, G, sqx, invx, sq, invn, r, j):
    R[0, j], R[1, j], R[2, j], R[3, j], R[4, j], R[5, j] = _entry(P, G, sqx, invx, sq, invn, r, j)


@njit(cache=True)
def _make_exact(W, X, P, G, r, j):
    """Replace an approximate product (bfloat16 search, ``vision.soinn``) by the float32 one."""
    P[r, j] = np.float32(_dot(X[r], W[j]))
    G[r, j] = 0.0


@njit(cache=True)
def _nearest_in_row(W, X, P, G, sqx, invx, sq, invn, r, node, n, a, b):
    """Smallest D (less its constant) of chunk input r to any node but ``node``: the
    entries that may hold it made exact first, the others ruled out by their bounds."""
    sx = float(sqx[r])
    ix = float(invx[r])
    ceiling = np.inf
    for j in range(n):  # the smallest upper bound (one root per node)
        if j != node:
            p = float(P[r, j]) - float(G[r, j])
            eu_hi = math.sqrt(max(sx + float(sq[j]) - 2.0 * p, 0.0))
            ceiling = min(ceiling, a * eu_hi + b * (1.0 - p * ix * invn[j]))
    nearest = np.inf
    for j in range(n):
        if j == node:
            continue
        e = float(G[r, j])
        inv = ix * invn[j]
        if e != 0.0:
            p = float(P[r, j]) + e
            co_lo = 1.0 - p * inv
            if b * co_lo > ceiling:  # ruled out by the cosine part alone (no root needed)
                continue
            if a * math.sqrt(max(sx + float(sq[j]) - 2.0 * p, 0.0)) + b * co_lo > ceiling:
                continue
            _make_exact(W, X, P, G, r, j)
        p = float(P[r, j])
        eu = math.sqrt(max(sx + float(sq[j]) - 2.0 * p, 0.0))
        nearest = min(nearest, a * eu + b * (1.0 - p * inv))
    return nearest


@njit(cache=True)
def _widen_after_move(bounds, W, sq, moved, m, n, R):
    """Fold the distances of the moved nodes (winner first) into the bounds.

    Pairs inside ``moved`` are computed directly. For the others, with x the input and
    w' = (1-e) w + e x: a new maximum needs ``EU(x, j) > EU_max`` (convexity:
    EU(w', j) <= (1-e) EU(w, j) + e EU(x, j)), the same for CO while CO_max <= 1; a new
    minimum for the winner needs j within EU(x, w') of the minimum (triangle inequality
    through x; the same for the chordal distance). A neighbour's 1/(100 M) nudge is
    checked against the winner and the other neighbours only (soinn.py, Q2). ``R`` is the
    input's row (:func:`_fill`): its bounds select where the row is approximate.
    """
    for p in range(m):
        for q in range(p + 1, m):
            eu, co = _pair(W, sq, moved[p], moved[q])
            _fold(bounds, eu, co)
    winner = moved[0]
    slack = 1.0 + _SLACK
    r_eu = R[3, winner] * slack + _SLACK
    r_ch = math.sqrt(max(2.0 * R[5, winner], 0.0)) * slack + _SLACK
    near_eu = bounds[0] + r_eu
    near_co = (math.sqrt(max(2.0 * bounds[2], 0.0)) + r_ch) ** 2 / 2.0
    far_eu = bounds[1] / slack - _SLACK
    far_co = bounds[3] / slack - _SLACK if bounds[3] <= 1.0 else -np.inf
    for j in range(n):
        near = R[2, j] < near_eu or R[4, j] < near_co
        far = R[3, j] > far_eu or R[5, j] > far_co
        if not (near or far):
            continue
        is_moved = False
        for p in range(m):
            if moved[p] == j:
                is_moved = True
        if is_moved:
            continue
        if near:
            eu, co = _pair(W, sq, winner, j)
            _fold(bounds, eu, co)
        if far:
            for p in range(m):
                eu, co = _pair(W, sq, moved[p], j)
                _fold(bounds, eu, co)


@njit(cache=True)
def _sort_small(values, lo, hi):
    """Sort ``values[lo:hi]`` in place (insertion sort: a node has a few neighbours)."""
    for p in range(lo + 1, hi):
        v = values[p]
        q = p - 1
        while q >= lo and values[q] > v:
            values[q + 1] = values[q]
            q -= 1
        values[q + 1] = v


@njit(cache=True)
def _arrive(arrivals, co):
    """Count an input's cosine distance to its nearest node: how far the memory was from
    what it is taught, the scale of :meth:`vision.soinn.LBSOINN.novelty` (Q13)."""
    arrivals[0] += 1.0
    arrivals[1] += co


@njit(cache=True)
def learn_chunk(W, sq, label, wins, points, sum_eu, sum_co, won, fresh, nbr, age, deg, bounds, synced,
                X, sqx, invx, Q, P, G, labels, start, n, alpha, age_max, plain, scale, arrivals):
    """Learn inputs ``start:`` of the chunk; returns (next input, node count, status).

    ``scale`` multiplies the similarity thresholds (``vision.soinn``, Q14); ``arrivals``
    ([count, sum], float64) gains every input's cosine distance to its nearest node (Q13).

    ``P[r, j] = x_r . w_j`` for the chunk's inputs and the *current* nodes: a new node's
    column is a column of the chunk's Gram matrix ``Q``, a moved node's follows linearly
    (every move is a convex combination of the node and the input), so every row stays
    exact. An input's distances to all nodes are computed from its row when it comes.

    ``G[r, j]`` bounds the error of ``P[r, j]`` (0: a float32 product). Where the chunk's
    products with the old nodes were taken in bfloat16 (``vision.soinn``, the search), an
    entry is made exact (one float32 dot product) only where its bounds leave a decision
    open: whether the node may be one of the two winners, may widen the distance bounds,
    or may pass a triangle filter. Every decision is the one exact products give.
    ``synced[j]`` is cleared for every node created or moved (its bfloat16 copy is stale).
    """
    B = X.shape[0]
    K = nbr.shape[1]
    moved = np.empty(K + 1, dtype=np.int64)
    rates = np.empty(K + 1)
    cap = n + B - start
    invn = np.empty(cap)  # 1 / |w_j|, kept with sq
    for j in range(n):
        invn[j] = 1.0 / max(math.sqrt(float(sq[j])), 1e-30)
    R = np.empty((6, cap))  # the current input's EU, CO and their bounds to every node (_fill)
    for i in range(start, B):
        c = labels[i]
        for j in range(n):
            _fill(R, P, G, sqx, invx, sq, invn, i, j)
        insert = n < 2
        a = b = 0.0
        a1 = a2 = -1
        if n == 1:
            a1 = 0
            if G[i, 0] != 0.0:
                _make_exact(W, X, P, G, i, 0)
                _fill(R, P, G, sqx, invx, sq, invn, i, 0)
        if not insert:
            a, b, cst = mix(bounds, alpha)
            # approximate entries that may hold one of the two winners become exact: those
            # whose lower bound is within the second smallest upper bound
            h1 = h2 = np.inf
            for j in range(n):
                dj = a * R[3, j] + b * R[5, j]
                if dj < h1:
                    h2, h1 = h1, dj
                elif dj < h2:
                    h2 = dj
            for j in range(n):
                if G[i, j] != 0.0 and a * R[2, j] + b * R[4, j] <= h2:
                    _make_exact(W, X, P, G, i, j)
                    _fill(R, P, G, sqx, invx, sq, invn, i, j)
            d1 = d2 = np.inf
            for j in range(n):
                if G[i, j] != 0.0:
                    continue  # ruled out: farther than two exact candidates
                dj = a * R[0, j] + b * R[1, j]
                if dj < d1:
                    d2, a2 = d1, a1
                    d1, a1 = dj, j
                elif dj < d2:
                    d2, a2 = dj, j
            # The similarity test with thresholds scaled: D + c > scale (T + c), where c is D's
            # constant (left out of d1, d2 and T): (d + (1 - scale) c) / scale > T.
            shift = (1.0 - scale) * cst
            insert = (c != label[a1]
                      or _beyond((d1 + shift) / scale, a1, a2, W, sq, nbr, deg, fresh, n, P, G, X, sqx, invx, invn, R,
                                 a, b, plain)
                      or _beyond((d2 + shift) / scale, a2, a1, W, sq, nbr, deg, fresh, n, P, G, X, sqx, invx, invn, R,
                                 a, b, plain))
        if insert:
            if a1 >= 0:
                _arrive(arrivals, R[1, a1])
            for j in range(n):
                if G[i, j] != 0.0 and (R[2, j] < bounds[0] or R[3, j] > bounds[1] or R[4, j] < bounds[2]
                                       or R[5, j] > bounds[3]):
                    _make_exact(W, X, P, G, i, j)  # it may widen the bounds
                    _fill(R, P, G, sqx, invx, sq, invn, i, j)
                if G[i, j] == 0.0:
                    _fold(bounds, R[0, j], R[1, j])
            W[n] = X[i]
            synced[n] = False
            sq[n] = sqx[i]
            invn[n] = float(invx[i])
            label[n] = c
            wins[n] = 1.0
            points[n] = sum_eu[n] = sum_co[n] = 0.0
            won[n] = False
            fresh[n] = i
            deg[n] = 0
            for r in range(B):
                P[r, n] = Q[r, i]
                G[r, n] = 0.0
            n += 1
            continue
        join = label[a2] == c
        s12 = slot(nbr, deg, a1, a2)
        if join and s12 < 0 and (deg[a1] == K or deg[a2] == K):
            return i, n, NEED_DEGREE
        _arrive(arrivals, R[1, a1])  # (after the return above: a resumed input counts once)
        for s in range(deg[a1]):  # age the winner's edges (both ends)
            j = nbr[a1, s]
            age[a1, s] += 1
            age[j, slot(nbr, deg, j, a1)] = age[a1, s]
        if join:  # edges only join winners of the input's own class
            if s12 < 0:
                s12 = deg[a1]
                nbr[a1, s12] = a2
                deg[a1] += 1
                nbr[a2, deg[a2]] = a1
                age[a2, deg[a2]] = 0
                deg[a2] += 1
            else:
                age[a2, slot(nbr, deg, a2, a1)] = 0
            age[a1, s12] = 0
        m = 1 + deg[a1]
        moved[0] = a1
        if m > 1:  # density point, from the distances before the move
            for s in range(deg[a1]):
                moved[1 + s] = nbr[a1, s]
            # neighbours in index order: the sum, and so a density that denoising compares,
            # must not depend on the order of a node's neighbour slots (a loaded network
            # rebuilds them in another order)
            _sort_small(moved, 1, m)
            total_eu = total_co = 0.0
            for p in range(1, m):
                eu, co = _pair(W, sq, a1, moved[p])
                total_eu += eu
                total_co += co
            sum_eu[a1] += total_eu / (m - 1)
            sum_co[a1] += total_co / (m - 1)
            points[a1] += 1.0
            won[a1] = True
        wins[a1] += 1.0
        rates[0] = 1.0 / wins[a1]
        for p in range(1, m):
            rates[p] = 1.0 / (100.0 * wins[a1])
        for p in range(m):
            k = moved[p]
            e = rates[p]
            for t in range(W.shape[1]):
                W[k, t] += np.float32(e * (float(X[i, t]) - float(W[k, t])))
            synced[k] = False
            sq[k] = _dot(W[k], W[k])
            invn[k] = 1.0 / max(math.sqrt(float(sq[k])), 1e-30)
            fresh[k] = -1
            for r in range(B):
                P[r, k] = np.float32(float(P[r, k]) * (1.0 - e) + float(Q[r, i]) * e)
                if G[r, k] != 0.0:  # the error shrinks with the old product's weight; float32's rounding added
                    G[r, k] = np.float32(float(G[r, k]) * (1.0 - e) + _ROUNDING * abs(float(P[r, k])))
            _fill(R, P, G, sqx, invx, sq, invn, i, k)
        _widen_after_move(bounds, W, sq, moved, m, n, R)
        s = 0
        while s < deg[a1]:  # drop the winner's edges past age_max
            if age[a1, s] > age_max:
                j = nbr[a1, s]
                unlink(nbr, age, deg, j, a1)
                unlink(nbr, age, deg, a1, j)
            else:
                s += 1
    return B, n, DONE


@njit(cache=True)
def squared_norms(X):
    """Every row's squared norm, by :func:`_dot` (so a node's norm never depends on
    whether it was learned, moved, split or loaded)."""
    out = np.empty(X.shape[0], dtype=np.float32)
    for r in range(X.shape[0]):
        out[r] = _dot(X[r], X[r])
    return out


@njit(cache=True, fastmath=True)
def _inverse_distances(dots, sq_r, sq_w, inv_w, a, b, c, floor, out):
    """1 / max(D, floor) of one sample against every node, float32 (branch-free: vectorised)."""
    zero = np.float32(0.0)
    two = np.float32(2.0)
    one = np.float32(1.0)
    scale = b / np.sqrt(max(sq_r, np.float32(1e-30)))
    shift = b + c
    for j in range(dots.shape[0]):
        p = dots[j]
        e2 = sq_r + sq_w[j] - two * p
        e2 = e2 if e2 > zero else zero
        d = a * np.sqrt(e2) - p * scale * inv_w[j] + shift
        out[j] = one / (d if d > floor else floor)


@njit(cache=True)
def class_scores(dots, sq_x, sq_w, inv_w, labels, n_classes, a, b, c, floor, k):
    """Eq. (1)'s per-class sums of inverse distances and each sample's nearest node.

    ``dots`` (samples, nodes) are the samples' dot products with the nodes; D is eq. (3),
    ``a EU + b CO + c``, floored at ``floor``; ``inv_w`` the nodes' inverse norms. With
    ``k`` > 0 a class's sum runs over its ``k`` nodes nearest the sample only (the largest
    inverse distances; ``vision.soinn``, Q15). One pass over the products, where NumPy
    needed a dozen (this is the latency of classifying an object's views)."""
    R, N = dots.shape
    sums = np.zeros((R, n_classes))
    nearest = np.empty(R, dtype=np.int64)
    inv = np.empty(N, dtype=np.float32)
    top = np.empty((n_classes, max(k, 1)), dtype=np.float32)  # per class, its k largest, descending
    a32, b32, c32, floor32 = np.float32(a), np.float32(b), np.float32(c), np.float32(floor)
    for r in range(R):
        _inverse_distances(dots[r], sq_x[r], sq_w, inv_w, a32, b32, c32, floor32, inv)
        best = np.float32(-1.0)
        arg = 0
        if k > 0:
            top[:, :] = -1.0  # below every inverse distance (they are positive)
            last = k - 1
            for j in range(N):
                v = inv[j]
                cl = labels[j]
                if v > top[cl, last]:  # insert v in the class's descending list
                    q = last
                    while q > 0 and top[cl, q - 1] < v:
                        top[cl, q] = top[cl, q - 1]
                        q -= 1
                    top[cl, q] = v
                if v > best:
                    best = v
                    arg = j
            for cl in range(n_classes):
                total = 0.0
                for q in range(k):
                    if top[cl, q] > 0.0:
                        total += top[cl, q]
                sums[r, cl] = total
        else:
            for j in range(N):
                v = inv[j]
                sums[r, labels[j]] += v
                if v > best:
                    best = v
                    arg = j
        nearest[r] = arg
    return sums, nearest
