"""Bounding volume hierarchy over triangles, built on the host with binned SAH.

Surface area heuristic (Goldsmith & Salmon 1987; MacDonald & Booth 1990) evaluated over 16 centroid bins per
axis (Wald, "On fast Construction of SAH-based Bounding Volume Hierarchies", 2007). Nodes are laid out so that
an inner node's children are adjacent (left = first, right = first + 1); a leaf holds ``count`` triangles from
``first`` in the reordered triangle array. The kernel traverses with a 64-entry stack, so the depth is kept
below that (a median split takes over when a subtree gets deep).
"""

from __future__ import annotations

import numpy as np

LEAF_SIZE = 4
BINS = 16
MAX_DEPTH = 60


def build(tris: np.ndarray):
    """tris (n, 3, 3) float64 → (order, boxes (m, 6), info (m, 2) int32, depth)."""
    n = len(tris)
    lo_t, hi_t = tris.min(axis=1), tris.max(axis=1)
    cent = tris.mean(axis=1)
    order = np.arange(n)
    boxes: list[np.ndarray] = [None]  # type: ignore[list-item]
    info: list[list[int]] = [[0, 0]]
    max_depth = 0
    # work stack: (node index, start, end, depth) over `order`
    work = [(0, 0, n, 0)]
    while work:
        node, s, e, depth = work.pop()
        idx = order[s:e]
        lo, hi = lo_t[idx].min(0), hi_t[idx].max(0)
        boxes[node] = np.concatenate([lo, hi])
        max_depth = max(max_depth, depth)
        count = e - s
        split = None
        if count > LEAF_SIZE:
            c = cent[idx]
            clo, chi = c.min(0), c.max(0)
            ext = chi - clo
            if depth < MAX_DEPTH - 20:
                best = (np.inf, -1, 0.0)
                for ax in range(3):
                    if ext[ax] <= 0:
                        continue
                    b = np.minimum(((c[:, ax] - clo[ax]) / ext[ax] * BINS).astype(np.int64), BINS - 1)
                    cnt = np.bincount(b, minlength=BINS)
                    blo = np.full((BINS, 3), np.inf)
                    bhi = np.full((BINS, 3), -np.inf)
                    np.minimum.at(blo, b, lo_t[idx])
                    np.maximum.at(bhi, b, hi_t[idx])
                    # prefix (left) and suffix (right) boxes and counts for the BINS-1 split planes
                    llo, lhi = np.minimum.accumulate(blo, 0), np.maximum.accumulate(bhi, 0)
                    rlo = np.minimum.accumulate(blo[::-1], 0)[::-1]
                    rhi = np.maximum.accumulate(bhi[::-1], 0)[::-1]
                    lc, rc = np.cumsum(cnt), np.cumsum(cnt[::-1])[::-1]

                    def area(a, z):
                        d = np.maximum(z - a, 0)
                        return d[:, 0] * d[:, 1] + d[:, 1] * d[:, 2] + d[:, 2] * d[:, 0]

                    cost = area(llo[:-1], lhi[:-1]) * lc[:-1] + area(rlo[1:], rhi[1:]) * rc[1:]
                    cost = np.where((lc[:-1] > 0) & (rc[1:] > 0), cost, np.inf)
                    k = int(np.argmin(cost))
                    if cost[k] < best[0]:
                        best = (cost[k], ax, clo[ax] + ext[ax] * (k + 1) / BINS)
                leaf_cost = area_box(lo, hi) * count
                if best[1] >= 0 and best[0] < leaf_cost:
                    ax, plane = best[1], best[2]
                    mask = cent[idx, ax] < plane
                    if 0 < mask.sum() < count:
                        order[s:e] = np.concatenate([idx[mask], idx[~mask]])
                        split = s + int(mask.sum())
            if split is None and (count > 4 * LEAF_SIZE or depth >= MAX_DEPTH - 20):
                ax = int(np.argmax(ext))  # median split: bounded depth whatever the geometry
                part = np.argsort(c[:, ax], kind="stable")
                order[s:e] = idx[part]
                split = s + count // 2
        if split is None:
            info[node] = [s, count]
            continue
        left = len(boxes)
        boxes += [None, None]  # type: ignore[list-item]
        info += [[0, 0], [0, 0]]
        info[node] = [left, 0]
        work.append((left + 1, split, e, depth + 1))
        work.append((left, s, split, depth + 1))
    if max_depth >= MAX_DEPTH:
        raise RuntimeError(f"BVH depth {max_depth} exceeds the kernel's stack")
    return order, np.array(boxes), np.array(info, dtype=np.int32), max_depth


def area_box(lo, hi) -> float:
    d = np.maximum(hi - lo, 0)
    return float(d[0] * d[1] + d[1] * d[2] + d[2] * d[0])
