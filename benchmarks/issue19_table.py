"""The row type of issue 19's table and the timers its rows share (``benchmarks/issue19.py``).

A row is measured by a function ``issue19_<key>(quick=False) -> Row`` in the benchmark
module that owns it (``issue19.ROWS``); ``quick`` asks for a smaller case (fewer cars,
fewer repeats) that says in ``Row.case`` what it ran.
"""

import dataclasses
import time


@dataclasses.dataclass
class Row:
    """One row of issue 19's table, measured with its peer in the same run.

    ``ratio`` is ``value / peer`` in the sense of ``goal``: "x faster" rows
    (goal ``>= g``) give peer time / our time, "x the peer" rows (goal
    ``<= g``) our time / peer time. ``met`` compares it with the goal; ``bound``
    says what bounds the row when it is not met (or is empty).
    """

    path: str
    case: str
    value: str
    peer: str
    ratio: float
    goal: str
    met: bool
    bound: str = ""
    kernel: str = "numpy"

    def ratio_text(self) -> str:
        """The ratio as the goal reads it."""
        return f"{self.ratio:.1f}x" if self.ratio < 10 else f"{self.ratio:.0f}x"


def best(fn, repeat, clock=time.perf_counter):
    """Least time of ``repeat`` calls of ``fn`` [s] (the minimum filters a loaded machine)
    and the last result."""
    times = []
    out = None
    for _ in range(repeat):
        t0 = clock()
        out = fn()
        times.append(clock() - t0)
    return min(times), out


def faster(path, case, ours, peer_name, peer, goal, bound="", unit_ms=True, kernel="numpy"):
    """A ">= goal x faster than the peer" row from two times [s]."""
    ratio = peer / ours
    fmt = (lambda s: f"{s * 1e3:.2f} ms") if unit_ms else (lambda s: f"{s:.2f} s")
    return Row(path, case, fmt(ours), f"{peer_name} {fmt(peer)}", ratio, f">= {goal:g}x faster",
               ratio >= goal, "" if ratio >= goal else bound, kernel)


def at_most(path, case, ours, peer_name, peer, goal, bound="", unit_ms=True, kernel="numpy"):
    """A "<= goal x the peer" row from two times [s]."""
    ratio = ours / peer
    fmt = (lambda s: f"{s * 1e3:.2f} ms") if unit_ms else (lambda s: f"{s:.2f} s")
    return Row(path, case, fmt(ours), f"{peer_name} {fmt(peer)}", ratio, f"<= {goal:g}x the peer",
               ratio <= goal, "" if ratio <= goal else bound, kernel)
