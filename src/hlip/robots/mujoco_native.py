"""MuJoCo's C functions for numba-compiled code (addresses, argument tables): no Python round trip per call.

The estimator's tick interleaves MuJoCo calls (``mj_kinematics`` inside the closed chain's Newton
loop, the momentum observer's ``mj_comPos`` ... ``mj_jac``) with compiled arithmetic. Called from
Python, every MuJoCo call and every compiled kernel between them costs its own dispatch (0.5-1.5 us
each, about thirty a tick); called from inside one compiled function they cost a C call each.

How: the bindings expose the addresses of their ``mjModel`` / ``mjData`` structs
(``MjModel._address``, ``MjData._address``); the function addresses come from the shared library the
bindings load (``libmujoco.so.<version>`` next to the ``mujoco`` package, :func:`library_path`,
:func:`addresses`, :func:`function_table`); :mod:`hlip.numba_ccall`'s intrinsics (``call_p2`` for
``void f(m, d)``, ``call_p2ip`` for ``mj_rne``, ``call_p4`` for ``mj_mulM``, ``call_p5i`` for
``mj_jac``) cast those integers to C pointers and call. Addresses are runtime arguments,
not compile-time constants, so the kernels that use them stay cacheable (``cache=True``). The
numpy arrays the caller passes alongside (views of the same ``mjData``'s buffers) see what MuJoCo
writes: the calls are opaque to the compiler, which must assume they read and write any memory the
kernel can reach.

:func:`arg_table` describes many arrays by their addresses in one int64 table, from which compiled
code rebuilds them (``view_f1`` ... ``view_b2``): a call of such a kernel converts two arguments, not
hundreds (numba converts each array argument on every call, about 0.15 us each).

Only functions that cannot fail on valid inputs are listed (no ``mju_error`` path): a C error
cannot unwind through compiled frames.
"""

from __future__ import annotations

import glob
import os
from collections.abc import Sequence
from typing import Any

import mujoco
import numpy as np
from numba import carray, njit, types
from numba.extending import intrinsic
from numpy.typing import NDArray

from hlip import numba_cache
from hlip.numba_ccall import c_address

numba_cache.ensure_fresh()  # stale callers of edited kernels (hlip.numba_cache)

FloatArray = NDArray[np.float64]

__all__ = [
    "FUNCTIONS",
    "addresses",
    "arg_table",
    "function_table",
    "library_path",
    "view_b1",
    "view_b2",
    "view_bytes",
    "view_f1",
    "view_f1_at",
    "view_f2",
    "view_f2_at",
    "view_f3",
    "view_i1",
]

# the table's order: FUNCTIONS.index(name) is the function's row in function_table()
FUNCTIONS: tuple[str, ...] = (
    "mj_kinematics",
    "mj_comPos",
    "mj_crb",
    "mj_comVel",
    "mj_passive",
    "mj_rne",
    "mj_mulM",
    "mj_jac",
    "mju_mat2Quat",
)

_tables: dict[tuple[str, ...], NDArray[np.int64]] = {}


def library_path() -> str:
    """Path of the MuJoCo shared library of the installed bindings (the one ``import mujoco``
    loaded: ``libmujoco.so.<version>`` next to the package, else the first ``libmujoco.so*`` there).

    Raises:
        OSError: no ``libmujoco.so*`` next to the ``mujoco`` package.
    """
    here = os.path.dirname(mujoco.__file__)
    exact = os.path.join(here, f"libmujoco.so.{mujoco.__version__}")
    paths = [exact] if os.path.exists(exact) else sorted(glob.glob(os.path.join(here, "libmujoco.so*")))
    if not paths:
        raise OSError(f"no libmujoco.so* next to the mujoco package ({here})")
    return paths[0]


def addresses(names: Sequence[str]) -> NDArray[np.int64]:
    """(len(names),) addresses of MuJoCo's C functions ``names`` in :func:`library_path` (once per
    process and tuple of names; the caller must not write the array).

    Raises:
        OSError: the library is not found; AttributeError: it has no function of one of the names.
    """
    key = tuple(names)
    if key not in _tables:
        lib = library_path()
        _tables[key] = np.array([c_address(lib, name) for name in key], dtype=np.int64)
    return _tables[key]


def function_table() -> NDArray[np.int64]:
    """(len(FUNCTIONS),) addresses of the :data:`FUNCTIONS` (once per process)."""
    return addresses(FUNCTIONS)


def _pointer(nbtype: Any) -> Any:
    @intrinsic
    def as_pointer(typingctx: Any, addr: Any) -> Any:
        sig = types.CPointer(nbtype)(types.int64)

        def codegen(context: Any, builder: Any, signature: Any, args: Any) -> Any:
            return builder.inttoptr(args[0], context.get_value_type(types.CPointer(nbtype)))

        return sig, codegen

    return as_pointer


_pf, _pi, _pb = _pointer(types.float64), _pointer(types.int64), _pointer(types.boolean)
_pu = _pointer(types.uint8)


@njit(cache=True)
def view_bytes(address: int, n: int) -> NDArray[np.uint8]:
    """The ``n`` bytes at ``address`` as a uint8 array (the caller keeps the memory alive)."""
    return carray(_pu(address), (n,))


@njit(cache=True)
def view_f1_at(address: int, n: int) -> FloatArray:
    """The ``n`` floats at ``address`` as an array (the caller keeps the memory alive)."""
    return carray(_pf(address), (n,))


@njit(cache=True)
def view_f2_at(address: int, r: int, c: int) -> FloatArray:
    """The ``r c`` floats at ``address`` as a C-ordered (r, c) array (the caller keeps the memory
    alive)."""
    return carray(_pf(address), (r, c))


@njit(cache=True)
def view_f1(T: NDArray[np.int64], i: int) -> FloatArray:
    return carray(_pf(T[4 * i]), (T[4 * i + 1],))


@njit(cache=True)
def view_f2(T: NDArray[np.int64], i: int) -> FloatArray:
    return carray(_pf(T[4 * i]), (T[4 * i + 1], T[4 * i + 2]))


@njit(cache=True)
def view_f3(T: NDArray[np.int64], i: int) -> FloatArray:
    return carray(_pf(T[4 * i]), (T[4 * i + 1], T[4 * i + 2], T[4 * i + 3]))


@njit(cache=True)
def view_i1(T: NDArray[np.int64], i: int) -> NDArray[np.int64]:
    return carray(_pi(T[4 * i]), (T[4 * i + 1],))


@njit(cache=True)
def view_b1(T: NDArray[np.int64], i: int) -> NDArray[np.bool_]:
    return carray(_pb(T[4 * i]), (T[4 * i + 1],))


@njit(cache=True)
def view_b2(T: NDArray[np.int64], i: int) -> NDArray[np.bool_]:
    return carray(_pb(T[4 * i]), (T[4 * i + 1], T[4 * i + 2]))


def _kind(x: Any) -> str:
    if isinstance(x, np.ndarray):
        code = {np.dtype(np.float64): "f", np.dtype(np.int64): "i", np.dtype(np.bool_): "b"}[x.dtype]
        if not x.flags.c_contiguous or x.ndim > 3:
            raise ValueError(f"fused tick argument of shape {x.shape}: C-contiguous, at most 3-D")
        return f"{code}{x.ndim}"
    if isinstance(x, bool | np.bool_):
        return "b"
    if isinstance(x, int | np.integer):
        return "i"
    if isinstance(x, float | np.floating):
        return "f"
    raise TypeError(f"fused tick argument of type {type(x)}")


def arg_table(args: tuple[Any, ...], kinds: list[str]) -> tuple[NDArray[np.int64], FloatArray]:
    """``(T, S)`` describing ``args`` for a compiled function that rebuilds them (:func:`view_f1` ...):
    an array is ``(address, shape)`` in the four int64 slots ``T[4 i : 4 i + 4]``, an int or bool
    the slot ``T[4 i]``, a float ``S[i]``; ``kinds`` (``"f2"``: 2-D float64, ``"i1"``, ``"b1"``,
    scalars ``"f"``, ``"i"``, ``"b"``) must match. The caller keeps the arrays alive and in place."""
    got = [_kind(a) for a in args]
    if got != kinds:
        raise TypeError(f"fused tick arguments {got} differ from the kernel's {kinds}")
    T = np.zeros(4 * len(args), dtype=np.int64)
    S = np.zeros(len(args))
    for i, (a, k) in enumerate(zip(args, kinds, strict=True)):
        if isinstance(a, np.ndarray):
            T[4 * i] = a.ctypes.data
            T[4 * i + 1 : 4 * i + 1 + a.ndim] = a.shape
        elif k == "f":
            S[i] = a
        else:
            T[4 * i] = int(a)
    return T, S
