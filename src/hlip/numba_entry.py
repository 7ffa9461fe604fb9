"""numba's compiled function of one signature, called without the dispatcher's type resolution.

A numba ``njit`` dispatcher resolves its arguments' types on every call (~0.2-0.7 us for the
controller's 7- to 26-argument kernels). A caller whose arguments always have the same types can
call the compiled function of that signature directly (numba's ``entry_point`` of the overload):
it unboxes the arguments by the signature, unchecked. A scalar converts as the signature's type
(so an integer in a float's place on the first call would truncate later floats: ``ints`` names
the integer positions, and a signature with an integer elsewhere is refused), but an array of
another dtype or layout would be read wrongly: only for callers that pass their own arrays.
Where numba does not expose the overload (another version's internals, or a plain callable such
as a benchmark's timing wrapper) the functions return the callable itself. Used by the SSP
scalars and the fused tick (:mod:`hlip.robots.cassie.ssp_setup`, :mod:`hlip.robots.cassie.
controller`) and the touchdown kernel (:mod:`hlip.planner.compensation_kernel`).
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

from numba import types as nb_types

__all__ = ["compiled_entry", "entry_point"]


def entry_point(dispatcher: Any, *sample: Any, ints: tuple[int, ...] = ()) -> Callable[..., Any]:
    """The compiled function of ``dispatcher`` for the types of the arguments ``sample``, which it
    is called with once (the compile or the cache load): :func:`compiled_entry` after that call.
    For a kernel whose sample call has no effect that matters."""
    dispatcher(*sample)
    return compiled_entry(dispatcher, *sample, ints=ints)


def compiled_entry(dispatcher: Any, *args: Any, ints: tuple[int, ...] = ()) -> Callable[..., Any]:
    """The compiled function of ``dispatcher`` for the types of ``args``, which it was already
    called with (not called again: for a kernel whose call writes its outputs). ``ints``: the
    positions of the integer arguments; ``dispatcher`` itself when an integer scalar sits elsewhere,
    when it is not a numba dispatcher, or when it has no such signature."""
    try:
        sig = tuple(dispatcher.typeof_pyval(a) for a in args)
        if any(isinstance(ty, nb_types.Integer) and i not in ints for i, ty in enumerate(sig)):
            return dispatcher
        return dispatcher.overloads[sig].entry_point
    except (AttributeError, KeyError):  # (another numba's internals: the ordinary call)
        return dispatcher
