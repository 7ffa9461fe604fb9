"""Calls of C functions by address from numba-compiled code (no Python between the calls).

The controller's tick calls a few of MuJoCo's C functions (``mj_fwdPosition``, ``mj_solveM``, ...)
between its compiled kernels. Through the Python bindings each call costs about half a microsecond
of argument conversion; from inside a compiled kernel the same C function is a plain call. numba
calls a ``ctypes`` function directly, but a kernel that refers to one cannot be cached on disk (the
address is a "dynamic global"); these intrinsics take the function's address as an ordinary integer
argument instead, so the kernels that use them keep ``cache=True``.

Every pointer is passed as an integer (``uint64``: the address of a struct, or ``arr.ctypes.data``
of a C-contiguous float64 array) and ``int`` arguments as 32-bit integers, the x86-64 / AArch64 C
calling convention of ``void f(void*, ...)``. The intrinsics are named by their argument kinds after
the address (``call_p2ip``: pointer, pointer, int, pointer). :func:`c_address` gives a library
function's address (MuJoCo's library and its functions: :func:`hlip.robots.mujoco_native.addresses`).
This is the one implementation of such calls: the controller's kinematics and QP kernels
(robots/cassie/kernels.py, wbc/solvers/dual_active_set.py) and the estimator's fused tick
(sim/estimators/cassie_fused.py) all call through it.
The caller owns the lifetime of everything pointed to (the kernel only runs while its arguments are
alive). An error raised by the C function (MuJoCo's ``mju_error``) is not turned into a Python
exception here: its library's default handler runs.
"""

from __future__ import annotations

import ctypes
from typing import Any

from llvmlite import ir
from numba import types
from numba.extending import intrinsic

__all__ = [
    "c_address",
    "call_d_p5",
    "call_p2",
    "call_p2ip",
    "call_p3",
    "call_p3i",
    "call_p4",
    "call_p4i",
    "call_p5i",
    "call_p8",
    "call_p11",
    "call_p13",
]


def c_address(library: str, name: str) -> int:
    """The address of the C function ``name`` of the shared library at path ``library`` (opened
    with ``ctypes``: an already loaded library is the same instance)."""
    return int(ctypes.cast(getattr(ctypes.CDLL(library), name), ctypes.c_void_p).value or 0)


def _void_call(kinds: str, returns_double: bool = False) -> Any:
    """The codegen of ``void f(...)`` (``double f(...)`` with ``returns_double``) called through the
    address in ``args[0]``, its arguments after it in the order of ``kinds``: ``"p"`` a pointer
    (passed as a 64-bit integer, a narrower integer zero-extended), ``"i"`` a C ``int`` (truncated
    to 32 bits)."""

    def codegen(context: Any, builder: Any, signature: Any, args: Any) -> Any:
        i64, i32 = ir.IntType(64), ir.IntType(32)
        ret = ir.DoubleType() if returns_double else ir.VoidType()
        fnty = ir.FunctionType(ret, [i64 if k == "p" else i32 for k in kinds])
        fptr = builder.inttoptr(args[0], fnty.as_pointer())
        vals = []
        for k, a in zip(kinds, args[1:], strict=True):
            if k == "p":
                vals.append(builder.zext(a, i64) if a.type.width < 64 else a)
            else:
                vals.append(builder.trunc(a, i32) if a.type.width > 32 else a)
        value = builder.call(fptr, vals)
        return value if returns_double else context.get_dummy_value()

    return codegen


def _check(*tys: Any) -> None:
    for t in tys:
        if not isinstance(t, types.Integer):
            raise TypeError(f"an integer address or int expected, got {t}")


def _p2(typingctx: Any, fn: Any, a: Any, b: Any) -> Any:
    _check(fn, a, b)
    return types.void(fn, a, b), _void_call("pp")


def _p3(typingctx: Any, fn: Any, a: Any, b: Any, c: Any) -> Any:
    _check(fn, a, b, c)
    return types.void(fn, a, b, c), _void_call("ppp")


def _p4(typingctx: Any, fn: Any, a: Any, b: Any, c: Any, d: Any) -> Any:
    _check(fn, a, b, c, d)
    return types.void(fn, a, b, c, d), _void_call("pppp")


def _p2ip(typingctx: Any, fn: Any, a: Any, b: Any, i: Any, c: Any) -> Any:
    _check(fn, a, b, i, c)
    return types.void(fn, a, b, i, c), _void_call("ppip")


def _p3i(typingctx: Any, fn: Any, a: Any, b: Any, c: Any, i: Any) -> Any:
    _check(fn, a, b, c, i)
    return types.void(fn, a, b, c, i), _void_call("pppi")


def _p4i(typingctx: Any, fn: Any, a: Any, b: Any, c: Any, d: Any, i: Any) -> Any:
    _check(fn, a, b, c, d, i)
    return types.void(fn, a, b, c, d, i), _void_call("ppppi")


def _p5i(typingctx: Any, fn: Any, a: Any, b: Any, c: Any, d: Any, e: Any, i: Any) -> Any:
    _check(fn, a, b, c, d, e, i)
    return types.void(fn, a, b, c, d, e, i), _void_call("pppppi")


def _p8(typingctx: Any, fn: Any, a: Any, b: Any, c: Any, d: Any, e: Any, f: Any, g: Any, h: Any) -> Any:
    _check(fn, a, b, c, d, e, f, g, h)
    return types.void(fn, a, b, c, d, e, f, g, h), _void_call("p" * 8)


def _p11(
    typingctx: Any, fn: Any, a: Any, b: Any, c: Any, d: Any, e: Any, f: Any, g: Any, h: Any, i: Any, j: Any,
    k: Any,
) -> Any:  # fmt: skip
    _check(fn, a, b, c, d, e, f, g, h, i, j, k)
    return types.void(fn, a, b, c, d, e, f, g, h, i, j, k), _void_call("p" * 11)


def _p13(
    typingctx: Any, fn: Any, a: Any, b: Any, c: Any, d: Any, e: Any, f: Any, g: Any, h: Any, i: Any, j: Any,
    k: Any, l_: Any, m: Any,
) -> Any:  # fmt: skip
    _check(fn, a, b, c, d, e, f, g, h, i, j, k, l_, m)
    return types.void(fn, a, b, c, d, e, f, g, h, i, j, k, l_, m), _void_call("p" * 13)


def _d_p5(typingctx: Any, fn: Any, a: Any, b: Any, c: Any, d: Any, e: Any) -> Any:
    _check(fn, a, b, c, d, e)
    return types.float64(fn, a, b, c, d, e), _void_call("ppppp", returns_double=True)


# (typed Any: called from compiled code only, as ``call_p2(fn, a, b)`` etc.)
#: ``void fn(a, b)`` (two pointers: ``mj_kinematics(m, d)``, ``mju_mat2Quat(quat, mat)``, ...)
call_p2: Any = intrinsic(_p2)
#: ``void fn(a, b, c)`` (three pointers: ``mj_fullM(m, d, dst)``)
call_p3: Any = intrinsic(_p3)
#: ``void fn(a, b, c, d)`` (four pointers: ``mj_mulM(m, d, res, vec)``)
call_p4: Any = intrinsic(_p4)
#: ``void fn(a, b, int i, c)`` (two pointers, an int, a pointer: ``mj_rne(m, d, flg_acc, result)``)
call_p2ip: Any = intrinsic(_p2ip)
#: ``void fn(a, b, c, int i)`` (three pointers and an int: ``mj_jacSubtreeCom(m, d, jacp, body)``)
call_p3i: Any = intrinsic(_p3i)
#: ``void fn(a, b, c, d, int i)`` (four pointers and an int: ``mj_solveM(m, d, x, y, n)``)
call_p4i: Any = intrinsic(_p4i)
#: ``void fn(a, b, c, d, e, int i)`` (five pointers and an int: ``mj_jac(m, d, jacp, jacr, point, body)``)
call_p5i: Any = intrinsic(_p5i)
#: ``void fn(a, ..., h)`` (eight pointers: LAPACK's Fortran ``dgesv(n, nrhs, a, lda, ipiv, b, ldb, info)``)
call_p8: Any = intrinsic(_p8)
#: ``void fn(a, ..., k)`` (eleven pointers: BLAS's Fortran ``dgemv(trans, m, n, alpha, a, lda, x, incx,
#: beta, y, incy)``)
call_p11: Any = intrinsic(_p11)
#: ``void fn(a, ..., m)`` (thirteen pointers: BLAS's Fortran ``dgemm(transa, transb, m, n, k, alpha, a,
#: lda, b, ldb, beta, c, ldc)``)
call_p13: Any = intrinsic(_p13)
#: ``double fn(a, b, c, d, e)`` (five pointers: BLAS's Fortran ``ddot(n, x, incx, y, incy)``)
call_d_p5: Any = intrinsic(_d_p5)
