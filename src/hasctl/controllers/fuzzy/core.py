"""Compiled Mamdani inference for the 5x5 fuzzy schedulers (paper Eq. 22, Tables 1-4).

These functions are pure (no state, no allocation on the fast path) and are
meant to be called from other numba-compiled code, e.g. the simulation loop:

    e, lim_e = limit(e_raw, e_lo, e_hi)
    de, lim_de = limit(de_raw, de_lo, de_hi)
    k = infer(e, de, e_mf, de_mf, rules, out_mf)

Array layouts (float64, C-contiguous):

* ``e_mf``, ``de_mf``: (5, 3), row ``j`` = ``(a, b, c)`` of input label ``j``
  (NB, NS, ZE, PS, PB), with ``a < b < c``;
* ``out_mf``: (5, 3), row ``k`` = ``(a, b, c)`` of output label ``k``
  (S, MS, M, MB, B), with ``a < b < c``;
* ``rules``: int64 (5, 5), ``rules[i_de, j_e]`` = consequent index 0..4.

Inference: min for AND, min implication (clipping), max aggregation, centroid
defuzzification. The aggregate is piecewise linear, so its centroid is
computed exactly by integrating each linear piece between all breakpoints
(vertices, clip points, intersections); no sampling grid is used.

Nothing here allocates on the heap: the general centroid's work arrays live on the
stack (:func:`_stack_array`), so the simulation loop can be compiled without numba's
reference counting (:func:`hasctl.simulation.compiled_loop._run_chunk`).
"""

from __future__ import annotations

import numpy as np
from numba import types
from numba.core import cgutils
from numba.extending import intrinsic
from numba.np.arrayobj import populate_array

from ..._jit import njit

__all__ = ["limit", "infer", "infer_at", "infer_array", "centroid", "tri", "rule_strengths",
           "centroid_at"]

N_SETS = 5
"""Sets per partition (the compiled core supports exactly 5: NB..PB, S..B)."""
_N_PTS = 5 * N_SETS + 9 * N_SETS * (N_SETS - 1) // 2   # breakpoints of the general centroid


@intrinsic
def _stack_array(typingctx, rows, cols):
    """A float64 C array of shape ``(rows, cols)`` (literal ints; ``cols`` 0: 1-D of
    ``rows``) on the calling function's stack: no heap, no reference count (its
    memory-info pointer is null), valid until that function returns."""
    if not (isinstance(rows, types.IntegerLiteral) and isinstance(cols, types.IntegerLiteral)):
        return None
    n0, n1 = rows.literal_value, cols.literal_value
    shape = (n0,) if n1 == 0 else (n0, n1)
    arrty = types.Array(types.float64, len(shape), "C")

    def codegen(context, builder, signature, args):
        f8 = context.get_value_type(types.float64)
        data = cgutils.alloca_once(builder, f8, size=n0 * max(n1, 1))
        ary = context.make_array(arrty)(context, builder)
        intp = context.get_value_type(types.intp)
        strides = (8,) if n1 == 0 else (8 * n1, 8)
        populate_array(ary, data=data, shape=[intp(v) for v in shape],
                       strides=[intp(v) for v in strides], itemsize=intp(8), meminfo=None)
        return ary._getvalue()

    return arrty(rows, cols), codegen


@njit
def limit(x: float, lo: float, hi: float) -> tuple[float, bool]:
    """Limit ``x`` to ``[lo, hi]`` and report whether it was limited.

    Parameters
    ----------
    x : float
        Input value [universe units].
    lo, hi : float
        Bounds [universe units], ``lo <= hi``.

    Returns
    -------
    value : float
        ``min(max(x, lo), hi)``; a NaN passes through unchanged.
    limited : bool
        True if ``x`` was outside ``[lo, hi]``.
    """
    if x < lo:
        return lo, True
    if x > hi:
        return hi, True
    return x, False


@njit
def tri(x: float, a: float, b: float, c: float) -> float:
    """Triangular membership (paper Eq. 22), with ``mu(b) = 1``.

    Parameters
    ----------
    x : float
        Point [universe units].
    a, b, c : float
        Left foot, peak, right foot, ``a < b < c``.

    Returns
    -------
    float
        Membership degree in [0, 1].
    """
    if x <= a:
        return 0.0
    if x >= c:
        return 0.0
    if x < b:
        return (x - a) / (b - a)
    if x > b:
        return (c - x) / (c - b)
    return 1.0


@njit
def _seg(u0, m0, u1, m1):
    # exact area and first moment of the linear function through (u0,m0), (u1,m1)
    h = u1 - u0
    return 0.5 * h * (m0 + m1), h * (u0 * (2.0 * m0 + m1) + u1 * (m0 + 2.0 * m1)) / 6.0


@njit
def _piece(y0, y1, p, q):
    # exact area and moment over [y0, y1] of max(min(p, 1-u), min(q, u)), u = (y-y0)/(y1-y0):
    # the falling edge of one set (clipped at p) and the rising edge of its neighbour
    # (clipped at q), as in a chain partition. f - g is non-increasing, so the maximum
    # switches from f to g once, at us, where both equal v = min(p, q, 1/2).
    if max(p, q) <= 0.0:
        return 0.0, 0.0
    v = min(p, q, 0.5)
    if v == 0.5:
        us = 0.5
    elif p <= q:
        us = p
    else:
        us = 1.0 - q
    A = 0.0
    M = 0.0
    u_prev = 0.0
    m_prev = p
    if 1.0 - p < us:              # clip point of the falling edge, before the switch
        dA, dM = _seg(u_prev, m_prev, 1.0 - p, p)
        A += dA
        M += dM
        u_prev = 1.0 - p
        m_prev = p
    dA, dM = _seg(u_prev, m_prev, us, v)
    A += dA
    M += dM
    u_prev = us
    m_prev = v
    if q > us:                    # clip point of the rising edge, after the switch
        dA, dM = _seg(u_prev, m_prev, q, q)
        A += dA
        M += dM
        u_prev = q
        m_prev = q
    dA, dM = _seg(u_prev, m_prev, 1.0, q)
    A += dA
    M += dM
    h = y1 - y0
    return h * A, h * (y0 * A + h * M)


@njit
def _is_chain(tab, r):
    # each set's feet are its neighbours' peaks (S..B a "Ruspini chain", as in Tables 2, 4)
    for k in range(1, tab.shape[1]):
        if tab[r, k, 0] != tab[r, k - 1, 1]:
            return False
        if tab[r, k - 1, 2] != tab[r, k, 1]:
            return False
    return True


@njit
def _centroid_chain(w0, w1, w2, w3, w4, tab, r):
    # aggregate of a chain partition: on [b_k, b_k+1] only sets k and k+1 are non-zero
    area = 0.0
    mom = 0.0
    if w0 > 0.0:                  # outer rising edge of S, [a_0, b_0]
        a, b = tab[r, 0, 0], tab[r, 0, 1]
        h = b - a
        A1, M1 = _seg(0.0, 0.0, w0, w0)
        A2, M2 = _seg(w0, w0, 1.0, w0)
        area += h * (A1 + A2)
        mom += h * (a * (A1 + A2) + h * (M1 + M2))
    ws = (w0, w1, w2, w3, w4)
    for k in range(4):            # the inner pieces [b_k, b_k+1]
        dA, dM = _piece(tab[r, k, 1], tab[r, k + 1, 1], ws[k], ws[k + 1])
        area += dA
        mom += dM
    if w4 > 0.0:                  # outer falling edge of B, [b_4, c_4]
        b, c = tab[r, 4, 1], tab[r, 4, 2]
        h = c - b
        A1, M1 = _seg(0.0, w4, 1.0 - w4, w4)
        A2, M2 = _seg(1.0 - w4, w4, 1.0, 0.0)
        area += h * (A1 + A2)
        mom += h * (b * (A1 + A2) + h * (M1 + M2))
    if area <= 0.0:
        return np.nan
    return mom / area


@njit
def _aggregate(y, w, out_mf):
    m = 0.0
    for k in range(out_mf.shape[0]):
        if w[k] > 0.0:
            t = min(w[k], tri(y, out_mf[k, 0], out_mf[k, 1], out_mf[k, 2]))
            if t > m:
                m = t
    return m


@njit
def _sort_prefix(a, n):
    # ascending insertion sort of a[:n] in place; the points here are finite (no NaN),
    # so the sorted values are those of np.sort
    for i in range(1, n):
        v = a[i]
        j = i - 1
        while j >= 0 and a[j] > v:
            a[j + 1] = a[j]
            j -= 1
        a[j + 1] = v


@njit
def _centroid_general(w, out_mf):
    # any triangles: breakpoints = vertices, clip points and all intersections of the
    # lines carrying the pieces (rising edge, plateau, falling edge) of every pair of
    # fired sets; between consecutive breakpoints the aggregate is linear. The work
    # arrays are on the stack, sized for N_SETS sets (out_mf has N_SETS rows).
    n = out_mf.shape[0]
    slope = _stack_array(N_SETS, 3)
    icept = _stack_array(N_SETS, 3)
    pts = _stack_array(_N_PTS, 0)
    npts = 0
    lo = np.inf
    hi = -np.inf
    for k in range(n):
        a, b, c = out_mf[k, 0], out_mf[k, 1], out_mf[k, 2]
        slope[k, 0] = 1.0 / (b - a)
        icept[k, 0] = -a / (b - a)
        slope[k, 1] = 0.0
        icept[k, 1] = w[k]
        slope[k, 2] = -1.0 / (c - b)
        icept[k, 2] = c / (c - b)
        if w[k] > 0.0:
            pts[npts] = a
            pts[npts + 1] = b
            pts[npts + 2] = c
            pts[npts + 3] = a + w[k] * (b - a)
            pts[npts + 4] = c - w[k] * (c - b)
            npts += 5
            lo = min(lo, a)
            hi = max(hi, c)
    if npts == 0:
        return np.nan
    for j in range(n):
        if w[j] <= 0.0:
            continue
        for k in range(j + 1, n):
            if w[k] <= 0.0:
                continue
            for r in range(3):
                for s in range(3):
                    ds = slope[j, r] - slope[k, s]
                    if ds != 0.0:
                        y = (icept[k, s] - icept[j, r]) / ds
                        if (lo < y) & (y < hi):
                            pts[npts] = y
                            npts += 1
    _sort_prefix(pts, npts)
    ys = pts
    area = 0.0
    mom = 0.0
    m_prev = _aggregate(ys[0], w, out_mf)
    for i in range(1, npts):
        m = _aggregate(ys[i], w, out_mf)
        h = ys[i] - ys[i - 1]
        if h > 0.0:
            area += 0.5 * h * (m_prev + m)
            mom += h * (ys[i - 1] * (2.0 * m_prev + m) + ys[i] * (m_prev + 2.0 * m)) / 6.0
        m_prev = m
    if area <= 0.0:
        return np.nan
    return mom / area


@njit
def centroid(w: np.ndarray, out_mf: np.ndarray) -> float:
    """Exact centroid of the max-aggregate of output sets clipped at ``w``.

    Parameters
    ----------
    w : ndarray, shape (5,)
        Firing strength per output label (after max aggregation), in [0, 1].
    out_mf : ndarray, shape (5, 3)
        ``(a, b, c)`` of each output label, ``a < b < c``.

    Returns
    -------
    float
        ``int y mu(y) dy / int mu(y) dy`` [output units]; NaN if all ``w`` are 0.
    """
    tab = out_mf.reshape((1,) + out_mf.shape)
    if _is_chain(tab, 0):
        return _centroid_chain(w[0], w[1], w[2], w[3], w[4], tab, 0)
    return _centroid_general(w, out_mf)


@njit
def infer(e: float, de: float, e_mf: np.ndarray, de_mf: np.ndarray, rules: np.ndarray,
          out_mf: np.ndarray) -> float:
    """Mamdani inference of one 5x5 scheduler (paper Tables 1-4, Eq. 22).

    Parameters
    ----------
    e : float
        Error input [universe units], already limited by the caller to the
        rule base's complete range (see ``FuzzyScheduler.limits``).
    de : float
        Change-of-error input [universe units], already limited likewise.
    e_mf, de_mf : ndarray, float64, shape (5, 3)
        Input sets ``(a, b, c)`` for NB, NS, ZE, PS, PB.
    rules : ndarray, int64, shape (5, 5)
        ``rules[i_de, j_e]`` = consequent label index (0 = S .. 4 = B).
    out_mf : ndarray, float64, shape (5, 3)
        Output sets ``(a, b, c)`` for S, MS, M, MB, B.

    Returns
    -------
    float
        Crisp output (exact centroid) [output units]; NaN if no rule fires
        or an input is NaN.

    Notes
    -----
    Rule strength ``min(mu_de_i(de), mu_e_j(e))``; implication clips the
    consequent at that strength, aggregation takes the maximum, and the
    centroid of the piecewise-linear aggregate is integrated exactly. When
    the output sets form a chain (each set's feet at its neighbours' peaks,
    as in Tables 2 and 4) a closed form per segment is used, otherwise a
    general breakpoint sweep (slower).
    """
    return infer_at(e, de, e_mf.reshape((1, 5, 3)), 0, de_mf.reshape((1, 5, 3)), 0,
                    rules.reshape((1, 5, 5)), 0, out_mf.reshape((1, 5, 3)), 0)


@njit
def infer_at(e: float, de: float, e_tab: np.ndarray, ie: int, de_tab: np.ndarray, ide: int,
             rules_tab: np.ndarray, ir: int, out_tab: np.ndarray, io: int) -> float:
    """:func:`infer` on rows of stacked tables, without array views (the compiled loop's form).

    Parameters
    ----------
    e, de : float
        Inputs [universe units], already limited.
    e_tab, de_tab : ndarray, shape (m, 5, 3)
        Stacked input sets; rows ``ie``, ``ide`` are used.
    rules_tab : ndarray of int64, shape (m, 5, 5)
        Stacked rule tables; row ``ir``.
    out_tab : ndarray, shape (m, 5, 3)
        Stacked output sets; row ``io``.
    ie, ide, ir, io : int
        Rows.

    Returns
    -------
    float
        Crisp output [output units] (:func:`infer`).
    """
    if e != e:                    # NaN in, NaN out (the caller's loop reports it)
        return np.nan
    if de != de:
        return np.nan
    w0, w1, w2, w3, w4 = rule_strengths(e, de, e_tab, ie, de_tab, ide, rules_tab, ir)
    return centroid_at(w0, w1, w2, w3, w4, out_tab, io)


@njit
def rule_strengths(e: float, de: float, e_tab: np.ndarray, ie: int, de_tab: np.ndarray, ide: int,
                   rules_tab: np.ndarray, ir: int) -> tuple[float, ...]:
    """Firing strength of each output label: the max over its rules of
    ``min(mu_de_i(de), mu_e_j(e))`` (the first half of :func:`infer_at`).

    Parameters
    ----------
    e, de : float
        Inputs [universe units], already limited (not NaN).
    e_tab, de_tab : ndarray, shape (m, 5, 3)
        Stacked input sets; rows ``ie``, ``ide``.
    rules_tab : ndarray of int64, shape (m, 5, 5)
        Stacked rule tables; row ``ir``.
    ie, ide, ir : int
        Rows.

    Returns
    -------
    tuple of float
        ``(w_S, w_MS, w_M, w_MB, w_B)`` in [0, 1]; the same for every output set of the
        scheduler, so one block's outputs share it (:mod:`hasctl.controllers.kernels.step`).
    """
    me = _stack_array(N_SETS, 0)  # type: ignore[call-arg,var-annotated]  # numba intrinsic
    for j in range(5):
        me[j] = tri(e, e_tab[ie, j, 0], e_tab[ie, j, 1], e_tab[ie, j, 2])
    w0 = 0.0
    w1 = 0.0
    w2 = 0.0
    w3 = 0.0
    w4 = 0.0
    for i in range(5):
        md = tri(de, de_tab[ide, i, 0], de_tab[ide, i, 1], de_tab[ide, i, 2])
        if md <= 0.0:
            continue
        for j in range(5):
            mej = me[j]
            if mej <= 0.0:
                continue
            s = min(md, mej)
            k = rules_tab[ir, i, j]
            if k == 0:
                w0 = max(w0, s)
            elif k == 1:
                w1 = max(w1, s)
            elif k == 2:
                w2 = max(w2, s)
            elif k == 3:
                w3 = max(w3, s)
            else:
                w4 = max(w4, s)
    return w0, w1, w2, w3, w4


@njit
def centroid_at(w0: float, w1: float, w2: float, w3: float, w4: float, out_tab: np.ndarray, io: int
               ) -> float:
    """Exact centroid of output sets ``out_tab[io]`` clipped at the strengths ``w0..w4``
    (the second half of :func:`infer_at`; NaN if no strength is positive).

    Parameters
    ----------
    w0, w1, w2, w3, w4 : float
        Strengths of S .. B (:func:`rule_strengths`).
    out_tab : ndarray, shape (m, 5, 3)
        Stacked output sets.
    io : int
        Row.

    Returns
    -------
    float
        Crisp output [output units].
    """
    if _is_chain(out_tab, io):
        return _centroid_chain(w0, w1, w2, w3, w4, out_tab, io)
    w = _stack_array(N_SETS, 0)  # type: ignore[call-arg,var-annotated]  # numba intrinsic
    w[0], w[1], w[2], w[3], w[4] = w0, w1, w2, w3, w4
    return _centroid_general(w, out_tab[io])


@njit
def infer_array(e: np.ndarray, de: np.ndarray, e_mf: np.ndarray, de_mf: np.ndarray,
                rules: np.ndarray, out_mf: np.ndarray,
                e_lo: float, e_hi: float, de_lo: float, de_hi: float, do_limit: bool,
                out: np.ndarray) -> tuple[int, int]:
    """Vectorised :func:`infer` over 1-D arrays, limiting inputs if requested.

    Parameters
    ----------
    e, de : ndarray, float64, shape (n,)
        Inputs [universe units].
    e_mf, de_mf, rules, out_mf
        As in :func:`infer`.
    e_lo, e_hi, de_lo, de_hi : float
        Complete range of the rule base [universe units].
    do_limit : bool
        Limit the inputs to the complete range before inference.
    out : ndarray, float64, shape (n,)
        Written with the crisp outputs [output units].

    Returns
    -------
    n_limited_e, n_limited_de : int
        How many ``e`` / ``de`` values were outside the complete range
        (counted whether or not they were limited).
    """
    n_e = 0
    n_de = 0
    for k in range(e.shape[0]):
        x, le = limit(e[k], e_lo, e_hi)
        y, ld = limit(de[k], de_lo, de_hi)
        n_e += le
        n_de += ld
        if not do_limit:
            x = e[k]
            y = de[k]
        out[k] = infer(x, y, e_mf, de_mf, rules, out_mf)
    return n_e, n_de
