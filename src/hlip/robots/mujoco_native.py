"""MuJoCo's C functions called from numba-compiled code, without a Python round trip per call.

The estimator's tick interleaves MuJoCo calls (``mj_kinematics`` inside the closed chain's Newton
loop, the momentum observer's ``mj_comPos`` ... ``mj_jac``) with compiled arithmetic. Called from
Python, every MuJoCo call and every compiled kernel between them costs its own dispatch (0.5-1.5 us
each, about thirty a tick); called from inside one compiled function they cost a C call each.

How: the bindings expose the addresses of their ``mjModel`` / ``mjData`` structs
(``MjModel._address``, ``MjData._address``); the function addresses come from the shared library the
bindings load (``libmujoco.so.<version>`` next to the ``mujoco`` package, :func:`function_table`);
the intrinsics below cast those integers to C pointers and call. Addresses are runtime arguments,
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

import ctypes
import glob
import os
from typing import Any

import mujoco
import numpy as np
from llvmlite import ir
from numba import carray, njit, types
from numba.extending import intrinsic
from numpy.typing import NDArray

FloatArray = NDArray[np.float64]

__all__ = [
    "FUNCTIONS",
    "arg_table",
    "call_jac",
    "call_mat2quat",
    "call_md",
    "call_mulm",
    "call_rne",
    "function_table",
    "view_b1",
    "view_b2",
    "view_f1",
    "view_f2",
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

_table: NDArray[np.int64] | None = None


def _library() -> ctypes.CDLL:
    """The MuJoCo shared library of the installed bindings (the one ``import mujoco`` loaded)."""
    here = os.path.dirname(mujoco.__file__)
    exact = os.path.join(here, f"libmujoco.so.{mujoco.__version__}")
    paths = [exact] if os.path.exists(exact) else sorted(glob.glob(os.path.join(here, "libmujoco.so*")))
    if not paths:
        raise OSError(f"no libmujoco.so* next to the mujoco package ({here})")
    return ctypes.CDLL(paths[0])


def function_table() -> NDArray[np.int64]:
    """(len(FUNCTIONS),) addresses of the :data:`FUNCTIONS` (once per process)."""
    global _table
    if _table is None:
        lib = _library()
        _table = np.array(
            [ctypes.cast(getattr(lib, name), ctypes.c_void_p).value for name in FUNCTIONS], dtype=np.int64
        )
    return _table


def _ptr(builder: Any, value: Any) -> Any:
    return builder.inttoptr(value, ir.IntType(8).as_pointer())


def _call(builder: Any, fn: Any, args: list[Any], arg_types: list[Any]) -> None:
    fnty = ir.FunctionType(ir.VoidType(), arg_types)
    builder.call(builder.inttoptr(fn, fnty.as_pointer()), args)


_VOIDP = ir.IntType(8).as_pointer()
_INT = ir.IntType(32)


@intrinsic
def _call_md(typingctx: Any, fn: Any, m: Any, d: Any) -> Any:
    """``fn(m, d)``: ``void (const mjModel*, mjData*)`` (``mj_kinematics``, ``mj_comPos``, ``mj_crb``,
    ``mj_comVel``, ``mj_passive``); all three arguments are addresses (int64)."""
    sig = types.void(types.int64, types.int64, types.int64)

    def codegen(context: Any, builder: Any, signature: Any, args: Any) -> Any:
        f, mm, dd = args
        _call(builder, f, [_ptr(builder, mm), _ptr(builder, dd)], [_VOIDP, _VOIDP])
        return context.get_dummy_value()

    return sig, codegen


@intrinsic
def _call_rne(typingctx: Any, fn: Any, m: Any, d: Any, flg_acc: Any, result: Any) -> Any:
    """``mj_rne(m, d, flg_acc, result)``; ``result``: address of an (nv,) float64 buffer."""
    sig = types.void(types.int64, types.int64, types.int64, types.int64, types.int64)

    def codegen(context: Any, builder: Any, signature: Any, args: Any) -> Any:
        f, mm, dd, flg, res = args
        flg32 = builder.trunc(flg, _INT)
        argv = [_ptr(builder, mm), _ptr(builder, dd), flg32, _ptr(builder, res)]
        _call(builder, f, argv, [_VOIDP, _VOIDP, _INT, _VOIDP])
        return context.get_dummy_value()

    return sig, codegen


@intrinsic
def _call_mulm(typingctx: Any, fn: Any, m: Any, d: Any, res: Any, vec: Any) -> Any:
    """``mj_mulM(m, d, res, vec)``: ``res = M vec``; ``res``, ``vec``: addresses of (nv,) buffers."""
    sig = types.void(types.int64, types.int64, types.int64, types.int64, types.int64)

    def codegen(context: Any, builder: Any, signature: Any, args: Any) -> Any:
        f, mm, dd, r, v = args
        argv = [_ptr(builder, mm), _ptr(builder, dd), _ptr(builder, r), _ptr(builder, v)]
        _call(builder, f, argv, [_VOIDP] * 4)
        return context.get_dummy_value()

    return sig, codegen


@intrinsic
def _call_jac(typingctx: Any, fn: Any, m: Any, d: Any, jacp: Any, jacr: Any, point: Any, body: Any) -> Any:
    """``mj_jac(m, d, jacp, jacr, point, body)``; ``jacp``, ``jacr``: addresses of (3, nv) buffers,
    ``point``: address of 3 float64."""
    sig = types.void(*([types.int64] * 7))

    def codegen(context: Any, builder: Any, signature: Any, args: Any) -> Any:
        f, mm, dd, jp, jr, pt, b = args
        argv = [_ptr(builder, x) for x in (mm, dd, jp, jr, pt)] + [builder.trunc(b, _INT)]
        _call(builder, f, argv, [_VOIDP] * 5 + [_INT])
        return context.get_dummy_value()

    return sig, codegen


@intrinsic
def _call_mat2quat(typingctx: Any, fn: Any, quat: Any, mat: Any) -> Any:
    """``mju_mat2Quat(quat, mat)``; addresses of 4 and 9 float64."""
    sig = types.void(types.int64, types.int64, types.int64)

    def codegen(context: Any, builder: Any, signature: Any, args: Any) -> Any:
        f, q, mt = args
        _call(builder, f, [_ptr(builder, q), _ptr(builder, mt)], [_VOIDP, _VOIDP])
        return context.get_dummy_value()

    return sig, codegen


def _pointer(nbtype: Any) -> Any:
    @intrinsic
    def as_pointer(typingctx: Any, addr: Any) -> Any:
        sig = types.CPointer(nbtype)(types.int64)

        def codegen(context: Any, builder: Any, signature: Any, args: Any) -> Any:
            return builder.inttoptr(args[0], context.get_value_type(types.CPointer(nbtype)))

        return sig, codegen

    return as_pointer


_pf, _pi, _pb = _pointer(types.float64), _pointer(types.int64), _pointer(types.boolean)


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


# typed as Any for mypy (numba's intrinsic objects take the typing context as a first argument)
call_md: Any = _call_md
call_rne: Any = _call_rne
call_mulm: Any = _call_mulm
call_jac: Any = _call_jac
call_mat2quat: Any = _call_mat2quat
