"""Counterbalancing: the balanced Latin square (Williams design) of condition orders."""

from __future__ import annotations

__all__ = ["balanced_latin_square"]


def balanced_latin_square(n: int) -> list[list[int]]:
    """Orders of ``n`` conditions, one row per participant group.

    Row 0 is 0, 1, n−1, 2, n−2, …; row r adds r (mod n). For even ``n`` the n rows put
    every condition once in every position and every ordered pair of conditions once next
    to each other; for odd ``n`` the n rows are followed by their reverses (2n rows), which
    balances the pairs. Participant i takes row ``i % len(rows)``.

    Parameters
    ----------
    n : int
        Number of conditions, >= 1.

    Returns
    -------
    list of list of int
        ``n`` rows (even ``n``) or ``2 n`` (odd ``n``, n > 1), each a permutation of
        ``range(n)``.
    """
    if isinstance(n, bool) or not isinstance(n, int) or n < 1:
        raise ValueError(f"n must be an integer >= 1, got {n!r}")
    first = [0]
    lo, hi = 1, n - 1
    while len(first) < n:
        first.append(lo if len(first) % 2 else hi)
        if len(first) % 2:
            hi -= 1
        else:
            lo += 1
    rows = [[(x + r) % n for x in first] for r in range(n)]
    if n % 2 and n > 1:
        rows += [row[::-1] for row in rows]
    return rows
