"""Named output (task) rows of the whole-body controller: value, Jacobian and ``Jdot qdot``.

A task is a block of outputs ``y = h(q)`` with ``ydot = J qdot`` and ``yddot = J qddot + Jdot qdot``
(seed Sec. IV-B); a robot's output set is a stack of named blocks (:func:`stack`), and every
per-output setting (CLF eps, tracking weight) is addressed by name through :func:`indices`, never
by a literal row number.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from hlip.errors import InvalidParameter

__all__ = ["OutputRows", "indices", "stack"]

FloatArray = NDArray[np.float64]


@dataclass(frozen=True)
class OutputRows:
    """A block of outputs: names, values ``y``, Jacobian ``jac`` (n, nv) and ``jdqd`` (n,)."""

    names: tuple[str, ...]
    y: FloatArray
    jac: FloatArray
    jdqd: FloatArray

    def ydot(self, qvel: FloatArray) -> FloatArray:
        """Output velocities ``J qdot``."""
        return self.jac @ qvel


def stack(*blocks: OutputRows) -> OutputRows:
    """Concatenate output blocks (in order)."""
    return OutputRows(
        names=tuple(n for b in blocks for n in b.names),
        y=np.concatenate([b.y for b in blocks]),
        jac=np.vstack([b.jac for b in blocks]),
        jdqd=np.concatenate([b.jdqd for b in blocks]),
    )


def indices(names: Sequence[str], wanted: Sequence[str]) -> NDArray[np.int64]:
    """Row indices of the outputs ``wanted`` in the output set ``names`` (read-only array).

    Raises:
        InvalidParameter: a wanted name is not in ``names``.
    """
    pos = {n: i for i, n in enumerate(names)}
    missing = [w for w in wanted if w not in pos]
    if missing:
        raise InvalidParameter("output", missing[0], "one of " + ", ".join(names))
    out = np.array([pos[w] for w in wanted], dtype=np.int64)
    out.flags.writeable = False
    return out
