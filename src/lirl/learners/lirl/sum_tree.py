"""Sum-tree kernels: O(log N) priority updates and batch sampling (MAER, paper §3.2, §3.6.1).

A tree over ``L`` leaves (``L`` a power of two) is one float64 array of
length ``2L``: node 1 is the root, node ``k`` has children ``2k`` and
``2k + 1``, leaf ``i`` is node ``L + i`` (node 0 is unused). Every inner node
is *recomputed* as the sum of its two children, never adjusted by a delta, so
a node's value depends only on the leaves below it: rebuilding a tree from
saved leaves (:func:`rebuild`) gives bit-for-bit the tree that incremental
updates built, and a resumed run samples exactly as the original would.

The functions are pure Numba loops over arrays, tested against
:func:`reference_find` (a cumulative sum and a binary search).
"""

from __future__ import annotations

import numpy as np
from numba import njit


def tree_leaves(capacity: int) -> int:
    """The number of leaves of a tree that holds ``capacity`` priorities (next power of two)."""
    return 1 << max(0, int(capacity - 1).bit_length())


@njit(cache=True)
def set_leaves(tree: np.ndarray, index: np.ndarray, value: np.ndarray) -> None:
    """Leaf ``index[j]`` ← ``value[j]`` (in order), each ancestor recomputed: O(len · log L)."""
    leaves = tree.shape[0] // 2
    for j in range(index.shape[0]):
        node = leaves + index[j]
        tree[node] = value[j]
        node //= 2
        while node >= 1:
            tree[node] = tree[2 * node] + tree[2 * node + 1]
            node //= 2


@njit(cache=True)
def rebuild(tree: np.ndarray) -> None:
    """Every inner node from the leaves, bottom up (the same sums :func:`set_leaves` makes)."""
    for node in range(tree.shape[0] // 2 - 1, 0, -1):
        tree[node] = tree[2 * node] + tree[2 * node + 1]


@njit(cache=True)
def find(tree: np.ndarray, mass: np.ndarray, out: np.ndarray) -> None:
    """``out[j]`` = the leaf whose cumulative interval holds ``mass[j]`` ∈ [0, root).

    One descent per draw. A child of zero mass is never entered, so rounding
    near an interval's end cannot select an empty (invalid) leaf.
    """
    leaves = tree.shape[0] // 2
    for j in range(mass.shape[0]):
        u = mass[j]
        node = 1
        while node < leaves:
            left = 2 * node
            if (u >= tree[left] and tree[left + 1] > 0.0) or tree[left] <= 0.0:
                u -= tree[left]
                node = left + 1
            else:
                node = left
        out[j] = node - leaves


def reference_find(leaf_values: np.ndarray, mass: np.ndarray) -> np.ndarray:
    """Plain reference for :func:`find`: the first leaf whose cumulative sum exceeds the mass."""
    return np.searchsorted(np.cumsum(leaf_values), mass, side="right")
