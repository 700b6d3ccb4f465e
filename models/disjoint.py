"""Disjoint sets (union-find) over hashable keys: which member points, coordinates or members
are joined into one group. Used by the linkage (rigid bodies), the fe mesh (shared coordinates)
and the mujoco rod builder (point clusters, rigid groups)."""

from __future__ import annotations


class DisjointSets:
    def __init__(self, keys=()):
        self.parent: dict = {k: k for k in keys}

    def find(self, k):
        """The root of ``k``'s set (``k`` joins as a set of its own if new); path halving."""
        parent = self.parent
        parent.setdefault(k, k)
        while parent[k] != k:
            parent[k] = parent[parent[k]]
            k = parent[k]
        return k

    def union(self, a, b):
        """Join the sets of ``a`` and ``b``; the root of ``a``'s set stays the root."""
        ra, rb = self.find(a), self.find(b)
        if ra != rb:
            self.parent[rb] = ra
        return ra

    def groups(self) -> dict:
        """root -> set of keys."""
        out: dict = {}
        for k in list(self.parent):
            out.setdefault(self.find(k), set()).add(k)
        return out
