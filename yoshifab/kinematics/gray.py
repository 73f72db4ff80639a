"""Actuation: one facet pair popped or pushed at a time (section 3.2).

A boom state is 3m bits; one actuation flips one bit. The reflected Gray code
visits every state flipping one bit per step; the fewest flips between two
states is their Hamming distance, and the shortest paths flip the differing
bits in any order.
"""

from __future__ import annotations

from itertools import permutations


def gray_code(bits: int) -> list[str]:
    """The reflected binary Gray code of ``bits`` bits, as bit strings."""
    if bits < 1:
        raise ValueError(f"bits = {bits}: must be >= 1")
    return [format(i ^ (i >> 1), f"0{bits}b") for i in range(2**bits)]


def _flip(s: str, i: int) -> str:
    return s[:i] + ("1" if s[i] == "0" else "0") + s[i + 1:]


def shortest_paths(a: str, b: str) -> list[list[str]]:
    """Every minimum-flip path from state ``a`` to ``b`` (same length bit strings)."""
    if len(a) != len(b) or set(a + b) - {"0", "1"}:
        raise ValueError(f"states {a!r}, {b!r}: give two bit strings of one length")
    diff = [i for i in range(len(a)) if a[i] != b[i]]
    paths = []
    for order in permutations(diff):
        s, path = a, [a]
        for i in order:
            s = _flip(s, i)
            path.append(s)
        paths.append(path)
    return paths


def boom_path(a, b) -> list[tuple[str, ...]]:
    """One shortest actuation path between two boom states (module by module)."""
    a, b = "".join(a), "".join(b)
    if len(a) != len(b) or len(a) % 3:
        raise ValueError("give two boom states of the same number of modules")
    s, path = a, [a]
    for i in range(len(a)):
        if a[i] != b[i]:
            s = _flip(s, i)
            path.append(s)
    return [tuple(p[k:k + 3] for k in range(0, len(p), 3)) for p in path]
