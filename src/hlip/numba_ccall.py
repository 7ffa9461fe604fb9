"""Calls of C functions by address from numba-compiled code (no Python between the calls).

The controller's tick calls a few of MuJoCo's C functions (``mj_fwdPosition``, ``mj_solveM``, ...)
between its compiled kernels. Through the Python bindings each call costs about half a microsecond
of argument conversion; from inside a compiled kernel the same C function is a plain call. numba
calls a ``ctypes`` function directly, but a kernel that refers to one cannot be cached on disk (the
address is a "dynamic global"); these intrinsics take the function's address as an ordinary integer
argument instead, so the kernels that use them keep ``cache=True``.

Every pointer is passed as an integer (``uint64``: the address of a struct, or ``arr.ctypes.data``
of a C-contiguous float64 array) and ``int`` arguments as 32-bit integers, the x86-64 / AArch64 C
calling convention of ``void f(void*, ...)``. :func:`c_address` gives a library function's address.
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

__all__ = ["c_address", "call_p2", "call_p3", "call_p3i", "call_p4i"]


def c_address(library: str, name: str) -> int:
    """The address of the C function ``name`` of the shared library at path ``library`` (opened
    with ``ctypes``: an already loaded library is the same instance)."""
    return int(ctypes.cast(getattr(ctypes.CDLL(library), name), ctypes.c_void_p).value or 0)


def _void_call(n_ptr: int, with_int: bool) -> Any:
    """The codegen of ``void f(n_ptr pointers[, int])`` called through the address in ``args[0]``."""

    def codegen(context: Any, builder: Any, signature: Any, args: Any) -> Any:
        i64 = ir.IntType(64)
        argtys: list[Any] = [i64] * n_ptr + ([ir.IntType(32)] if with_int else [])
        fnty = ir.FunctionType(ir.VoidType(), argtys)
        fptr = builder.inttoptr(args[0], fnty.as_pointer())
        vals = [builder.zext(a, i64) if a.type.width < 64 else a for a in args[1 : 1 + n_ptr]]
        if with_int:
            a = args[1 + n_ptr]
            vals.append(builder.trunc(a, ir.IntType(32)) if a.type.width > 32 else a)
        builder.call(fptr, vals)
        return context.get_dummy_value()

    return codegen


def _check(*tys: Any) -> None:
    for t in tys:
        if not isinstance(t, types.Integer):
            raise TypeError(f"an integer address or int expected, got {t}")


def _p2(typingctx: Any, fn: Any, a: Any, b: Any) -> Any:
    _check(fn, a, b)
    return types.void(fn, a, b), _void_call(2, False)


def _p3(typingctx: Any, fn: Any, a: Any, b: Any, c: Any) -> Any:
    _check(fn, a, b, c)
    return types.void(fn, a, b, c), _void_call(3, False)


def _p3i(typingctx: Any, fn: Any, a: Any, b: Any, c: Any, i: Any) -> Any:
    _check(fn, a, b, c, i)
    return types.void(fn, a, b, c, i), _void_call(3, True)


def _p4i(typingctx: Any, fn: Any, a: Any, b: Any, c: Any, d: Any, i: Any) -> Any:
    _check(fn, a, b, c, d, i)
    return types.void(fn, a, b, c, d, i), _void_call(4, True)


# (typed Any: called from compiled code only, as ``call_p2(fn, a, b)`` etc.)
#: ``void fn(a, b)`` (two pointers)
call_p2: Any = intrinsic(_p2)
#: ``void fn(a, b, c)`` (three pointers)
call_p3: Any = intrinsic(_p3)
#: ``void fn(a, b, c, int i)`` (three pointers and an int)
call_p3i: Any = intrinsic(_p3i)
#: ``void fn(a, b, c, d, int i)`` (four pointers and an int)
call_p4i: Any = intrinsic(_p4i)
