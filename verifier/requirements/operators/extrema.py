"""Minimum and maximum of many index ranges of one signal, in memory linear with a small
constant.

A full sparse table costs n log n numbers (21 copies of the signal at 10**6 samples, and
campaigns evaluate many long runs side by side). Here the signal is cut into blocks of
:data:`BLOCK` samples and a range is answered from three exact pieces:

* the extremum from its first sample to the end of that sample's block (a suffix scan),
* the extremum from the start of its last sample's block to that sample (a prefix scan),
* the extremum of the whole blocks in between, from a sparse table over the blocks'
  extrema (n / BLOCK numbers per level: 0.05 copies of the signal at 10**6 samples);

a range inside one block (shorter than BLOCK) comes from a short sparse table over the
samples those ranges touch (at most log2 BLOCK levels). The ranges are answered
:data:`CHUNK` at a time and the scans cover only the samples one chunk touches, so for
ranges that move along the signal (the sliding windows of the tracking and settling
operators) the
memory beyond the inputs and outputs is O(CHUNK + BLOCK) whatever the signal's length, and
the time O(n). Ranges in any order are answered too (a chunk's scans then span more of the
signal: slower, never more than a few copies of it).

min and max are exact, so the result equals the extremum of the range however it is
grouped (only the sign of a zero can differ between groupings).
"""

from __future__ import annotations

import numpy as np

#: samples per block (a range inside one block is answered by a short sparse table)
BLOCK = 256
#: ranges answered at a time
CHUNK = 1 << 12


def _floor_log2(length: np.ndarray) -> np.ndarray:
    """floor(log2(length)) of positive integers, exactly (frexp: length = m * 2**e with
    m in [0.5, 1), no rounding of a float logarithm)."""
    return np.frexp(length.astype(float))[1].astype(np.int64) - 1


class BlockTable:
    """Extrema (``ufunc`` = np.minimum or np.maximum) of the blocks of ``values`` and a
    sparse table over them: ``levels[k][i]`` is the extremum of blocks i .. i + 2**k - 1."""

    def __init__(self, values: np.ndarray, ufunc):
        self.values, self.f = values, ufunc
        self.fill = np.inf if ufunc is np.minimum else -np.inf
        n = len(values)
        full, nb = n // BLOCK, -(-n // BLOCK)
        blocks = np.empty(nb)
        if full:
            ufunc.reduce(values[:full * BLOCK].reshape(full, BLOCK), axis=1,
                         out=blocks[:full])
        if nb > full:
            blocks[full] = ufunc.reduce(values[full * BLOCK:])
        self.levels = [blocks]
        span = 1
        while 2 * span <= nb:
            prev = self.levels[-1]
            self.levels.append(ufunc(prev[:-span], prev[span:]))
            span *= 2

    def blocks(self, a: np.ndarray, b: np.ndarray) -> np.ndarray:
        """Extremum of the whole blocks [a, b) (b > a) of each pair."""
        k = _floor_log2(b - a)
        out = np.empty(len(a))
        for level in np.unique(k):
            sel = k == level
            table = self.levels[level]
            out[sel] = self.f(table[a[sel]], table[b[sel] - (1 << int(level))])
        return out

    def _scan(self, first_block: int, last_block: int, *, suffix: bool) -> np.ndarray:
        """Prefix (or suffix) extrema within each block of blocks first..last, flat, from
        the first block's start."""
        v = self.values
        a, b = first_block * BLOCK, (last_block + 1) * BLOCK
        sub = np.full(b - a, self.fill)
        part = v[a:min(b, len(v))]
        sub[:len(part)] = part
        grid = sub.reshape(-1, BLOCK)
        if suffix:
            grid = grid[:, ::-1]
        scanned = self.f.accumulate(grid, axis=1)
        if suffix:
            scanned = scanned[:, ::-1]
        return scanned.ravel()

    def _short(self, lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
        """Ranges no longer than a block: one level at a time over the samples they touch."""
        base, top = int(lo.min()), int(hi.max())
        cur = np.array(self.values[base:top], dtype=float)
        m = len(cur)
        length = hi - lo
        k = _floor_log2(length)
        out = np.empty(len(lo))
        for level in range(int(k.max()) + 1):
            span = 1 << level
            if level:
                half, keep = span >> 1, m - span + 1
                self.f(cur[:keep], cur[half:half + keep], out=cur[:keep])
            sel = k == level
            if sel.any():
                a, b = lo[sel] - base, hi[sel] - base - span
                out[sel] = self.f(cur[a], cur[b])
        return out

    def query(self, lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
        """Extremum of ``values[lo:hi]`` for each pair of one chunk (fill where empty)."""
        out = np.full(len(lo), self.fill)
        live = hi > lo
        if not live.any():
            return out
        bl = lo // BLOCK
        bh = (hi - 1) // BLOCK
        same = live & (bl == bh)
        if same.any():
            out[same] = self._short(lo[same], hi[same])
        cross = np.nonzero(live & (bl < bh))[0]
        if len(cross):
            lo_c, hi_c, bl_c, bh_c = lo[cross], hi[cross], bl[cross], bh[cross]
            first, last = int(bl_c.min()), int(bl_c.max())
            head = self._scan(first, last, suffix=True)[lo_c - first * BLOCK]
            first, last = int(bh_c.min()), int(bh_c.max())
            tail = self._scan(first, last, suffix=False)[hi_c - 1 - first * BLOCK]
            res = self.f(head, tail)
            mid = np.nonzero(bh_c > bl_c + 1)[0]
            if len(mid):
                res[mid] = self.f(res[mid], self.blocks(bl_c[mid] + 1, bh_c[mid]))
            out[cross] = res
        return out


def range_extrema(values, lo, hi, *, maximum: bool = True):
    """Minimum and maximum of ``values[lo:hi]`` for many half-open index ranges at once
    (``maximum=False``: the maxima are not computed and returned as None). Empty ranges
    give (+inf, -inf). Memory and time as in the module docstring."""
    v = np.asarray(values, dtype=float)
    lo = np.asarray(lo, dtype=np.int64)
    hi = np.asarray(hi, dtype=np.int64)
    shape = lo.shape
    lo, hi = lo.ravel(), hi.ravel()
    out_min = np.full(lo.shape, np.inf)
    out_max = np.full(lo.shape, -np.inf) if maximum else None
    if not len(v) or not (hi > lo).any():
        return out_min.reshape(shape), None if out_max is None else out_max.reshape(shape)
    tables = [(BlockTable(v, np.minimum), out_min)]
    if maximum:
        tables.append((BlockTable(v, np.maximum), out_max))
    for s in range(0, len(lo), CHUNK):
        for table, out in tables:
            out[s:s + CHUNK] = table.query(lo[s:s + CHUNK], hi[s:s + CHUNK])
    return out_min.reshape(shape), None if out_max is None else out_max.reshape(shape)
