"""The actuated Spring-loaded Inverted Pendulum (aSLIP), sagittal plane (seed Sec. III-A and Appendix).

A point mass ``m`` [kg] on two massless legs. Leg ``i`` is an actuated length ``L_i`` [m] (input
``L_ddot_i`` [m/s^2]) in series with a prismatic spring of deflection ``s_i`` [m]; the physical leg
length from foot to mass is ``r_i = L_i - s_i``. In contact the spring pushes along the leg with

    F_i = K(L_i) s_i + D(L_i) s_dot_i        [N],   unilateral: a leg never pulls (F_i >= 0),

where ``K`` [N/m] and ``D`` [N s/m] are the leg-spring model (seed: "functions of the leg length").

Single source of truth -- the Cartesian form. With mass position ``p = (x, z)`` [m], foot ``f_i = (a_i, 0)``
and unit leg vector ``u_i = (p - f_i) / r_i``::

    m p_ddot = sum_i c_i F_i u_i - m g e_z,       r_i = |p - f_i|,  s_i = L_i - r_i,
    s_dot_i = L_dot_i - u_i . p_dot,

with contact flags ``c_i`` (SSP: one leg, DSP: both). ``s_i`` is algebraic (not a state), so the state
is ``X = [x, z, x_dot, z_dot, L_0, L_dot_0, L_1, L_dot_1]`` with legs indexed physically (0 = left,
1 = right). These equations are written once, as CasADi symbolic expressions (:func:`rhs_expression`);
the simulator evaluates the compiled functions numerically and the trajectory optimization uses the
same expressions symbolically.

Equivalence with the Appendix's polar form (checked in tests/test_aslip_model.py): with the leg angle
``q_i`` from the vertical (``x - a_i = r_i sin q_i``, ``z = r_i cos q_i``) the Cartesian law gives exactly
the Appendix's SSP and DSP equations, e.g. ``r_ddot_1 = (F_1 + F_2 cos(q_1 - q_2)) / m - g cos q_1 +
r_1 q_dot_1^2`` and ``s_ddot_i = L_ddot_i - r_ddot_i``. Two typos of the Appendix: the SSP line
``r_ddot_1 = ... + r beta_dot_1^2`` means ``r_1``, and the impact map's ``q_dot_2^+ = (q_dot_1 r_dot_1
cos(q_1 - q_2) + r_dot_1 sin(q_1 - q_2)) / r_2`` must read ``(q_dot_1 r_1 cos(q_1 - q_2) + r_dot_1
sin(q_1 - q_2)) / r_2`` (the tangential speed of the mass is ``r_1 q_dot_1``; the printed term has units
m/s^2, not m/s).

Impact map (Appendix): the mass velocity and ``L_dot`` are continuous at touchdown, so ``X`` is
continuous and the map is the identity on ``X``; the landing leg's spring rate jumps to
``s_dot_2^+ = L_dot_2 - r_dot_2^+`` (with ``s_2^+ = 0``), which :func:`leg_kinematics` returns.
"""

from __future__ import annotations

import ctypes
import hashlib
import math
import os
import shutil
import subprocess
import tempfile
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Protocol, runtime_checkable

import casadi as ca
import numpy as np
from numpy.typing import ArrayLike, NDArray

from hlip.errors import InvalidParameter

__all__ = [
    "CASSIE_TOTAL_MASS",
    "STATE_NAMES",
    "ASLIPParams",
    "ConstantLegSpring",
    "Dynamics",
    "LegSpringLike",
    "NativeFunction",
    "build_dynamics",
    "energy",
    "leg_forces",
    "leg_kinematics",
    "limited_extension",
    "polar_accelerations",
    "rhs_expression",
]

FloatArray = NDArray[np.float64]

CASSIE_TOTAL_MASS = 33.31  # [kg], total mass of the menagerie Cassie model (docs/aslip.md)
STATE_NAMES = ("x", "z", "x_dot", "z_dot", "L0", "L_dot0", "L1", "L_dot1")
NX = 8
LEG_LIMIT_SMOOTHING = 1e-2  # [m], half-width of the rounding of the push-off extension's limit at leg_max
NCONST = 9  # simulator constants of a tick: feet (2), contact (2), Kp, Kd, output weights (2), h


@runtime_checkable
class LegSpringLike(Protocol):
    """Anything with ``stiffness(L)`` [N/m] and ``damping(L)`` [N s/m] that works on floats, numpy arrays
    and CasADi symbols (plain polynomial arithmetic), e.g. ``hlip.robots.cassie.leg_spring.LegSpring``."""

    def stiffness(self, L: Any) -> Any: ...

    def damping(self, L: Any) -> Any: ...


@dataclass(frozen=True)
class ConstantLegSpring:
    """Leg spring with constant stiffness ``K`` [N/m] and damping ``D`` [N s/m].

    Defaults are the seed authors' later planar aSLIP values (8000 N/m, 100 N s/m)."""

    K: float = 8000.0
    D: float = 100.0

    def __post_init__(self) -> None:
        if not (math.isfinite(self.K) and self.K > 0):
            raise InvalidParameter("K", self.K, "finite and > 0 [N/m]")
        if not (math.isfinite(self.D) and self.D >= 0):
            raise InvalidParameter("D", self.D, "finite and >= 0 [N s/m]")

    def stiffness(self, L: Any) -> Any:
        """K(L) = K [N/m] (broadcast to the shape/type of ``L``)."""
        return self.K + 0.0 * L

    def damping(self, L: Any) -> Any:
        """D(L) = D [N s/m] (broadcast to the shape/type of ``L``)."""
        return self.D + 0.0 * L


@dataclass(frozen=True)
class ASLIPParams:
    """Physical parameters of the aSLIP (SI units).

    Attributes:
        m: Point mass [kg]; default the Cassie model's total mass, 33.31 kg.
        g: Gravity [m/s^2].
        spring: Leg spring model (``stiffness(L)`` [N/m], ``damping(L)`` [N s/m]).
        leg_min, leg_max: Range of the actuated leg length L [m].
        max_leg_accel: Bound on |L_ddot| [m/s^2] (the input).
    """

    m: float = CASSIE_TOTAL_MASS
    g: float = 9.81
    spring: LegSpringLike = field(default_factory=ConstantLegSpring)
    leg_min: float = 0.5
    leg_max: float = 1.05
    max_leg_accel: float = 500.0

    def __post_init__(self) -> None:
        for name in ("m", "g", "leg_min", "leg_max", "max_leg_accel"):
            v = getattr(self, name)
            if not (isinstance(v, int | float) and math.isfinite(v) and v > 0):
                raise InvalidParameter(name, v, "a finite number > 0")
        if self.leg_min >= self.leg_max:
            raise InvalidParameter("leg_min", self.leg_min, f"< leg_max = {self.leg_max}")
        if not isinstance(self.spring, LegSpringLike):
            raise InvalidParameter("spring", self.spring, "an object with stiffness(L) and damping(L)")


def leg_kinematics(X: Any, foot: Any, leg: int) -> tuple[Any, Any, Any, Any, Any, Any]:
    """Leg ``leg`` (0 or 1) relative to a foot at ground position ``foot`` [m].

    Works on CasADi symbols and numpy arrays (states as rows ``X[k]`` of a column block or vectors).
    Returns ``(r, ux, uz, r_dot, s, s_dot)``: physical length [m], unit vector foot->mass, its rate
    [m/s], spring deflection ``s = L - r`` [m] and rate ``s_dot = L_dot - r_dot`` [m/s].
    """
    dx = X[0] - foot
    z = X[1]
    r = (dx * dx + z * z) ** 0.5
    ux, uz = dx / r, z / r
    r_dot = ux * X[2] + uz * X[3]
    L, L_dot = X[4 + 2 * leg], X[5 + 2 * leg]
    return r, ux, uz, r_dot, L - r, L_dot - r_dot


def _raw_force(params: ASLIPParams, X: Any, foot: Any, leg: int) -> tuple[Any, Any, Any]:
    _, ux, uz, _, s, s_dot = leg_kinematics(X, foot, leg)
    L = X[4 + 2 * leg]
    F = params.spring.stiffness(L) * s + params.spring.damping(L) * s_dot
    return F, ux, uz


def rhs_expression(
    params: ASLIPParams, X: Any, U: Any, feet: Any, contact: Any, *, clip: bool
) -> tuple[Any, Any]:
    """State derivative of the Cartesian aSLIP law (module docstring) as a CasADi expression.

    Args:
        X: state (8) [m, m, m/s, m/s, m, m/s, m, m/s]; U: inputs (L_ddot_0, L_ddot_1) [m/s^2];
        feet: foot ground positions (a_0, a_1) [m]; contact: flags (c_0, c_1) in {0, 1}.
        clip: clip each raw force at 0 (the simulator's unilateral contact); the trajectory
            optimization uses ``clip=False`` and constrains ``F >= 0`` instead.

    Returns:
        ``(X_dot, F)`` with the leg forces ``F = (c_0 F_0, c_1 F_1)`` [N] (clipped if ``clip``).
    """
    ax = 0.0
    az = -params.g
    forces = []
    for i in range(2):
        F, ux, uz = _raw_force(params, X, feet[i], i)
        if clip:
            F = ca.fmax(F, 0.0)
        F = contact[i] * F
        forces.append(F)
        ax = ax + F * ux / params.m
        az = az + F * uz / params.m
    X_dot = ca.vertcat(X[2], X[3], ax, az, X[5], U[0], X[7], U[1])
    return X_dot, ca.vertcat(*forces)


@dataclass(frozen=True)
class Dynamics:
    """Compiled CasADi functions of one :class:`ASLIPParams` (the numerical face of the model).

    Attributes:
        f: ``(X, U, feet, contact) -> (X_dot, F)`` with unilateral (clipped) forces.
        f_raw: the same without clipping (trajectory optimization).
        raw_forces: ``(X, feet) -> F_raw`` [N], the unclipped forces of both legs (guards).
        step: one RK4 tick with the tracking controller (seed Eq. 20) evaluated at its start and held
            (zero-order hold), one flat argument ``[X (8), des (6), const (9)] -> [X_next (8),
            F_raw(X_next) (2)]`` with ``des = (L^d_0, L_dot^d_0, L_ddot^d_0, L^d_1, L_dot^d_1,
            L_ddot^d_1)`` and ``const = (feet (2), contact (2), Kp [1/s^2], Kd [1/s], w (2), h [s])``;
            ``w_i`` in [0, 1] weighs the vertical correction of leg i's tracked output (applied only
            in contact; :func:`_tracked_output`).
        chunks: ``step`` accumulated over ``n`` ticks, for each ``n`` in ``chunk_sizes``:
            ``(X0 (8), des (6 x n), const (9)) -> (X (8 x n), F_raw (2 x n))``, column k = end of tick k.
        chunk_sizes: Available chunk lengths (ascending).
    """

    params: ASLIPParams
    f: ca.Function
    f_raw: ca.Function
    raw_forces: ca.Function
    step: Any
    chunks: dict[int, Any]
    chunk_sizes: tuple[int, ...]


class NativeFunction:
    """A CasADi-generated C function called through :mod:`ctypes` on numpy buffers.

    Same call convention as the :class:`casadi.Function` it was generated from (dense inputs, any
    array-like of the right size), but returns numpy arrays (a tuple if several outputs) without the
    element-by-element DM conversion that dominates small CasADi calls from Python."""

    def __init__(self, so_path: Path, fn: ca.Function) -> None:
        name = fn.name()
        lib = ctypes.CDLL(str(so_path))
        dptr = ctypes.POINTER(ctypes.c_double)
        self._f = getattr(lib, name)
        self._f.restype = ctypes.c_int
        self._f.argtypes = [
            ctypes.POINTER(dptr),
            ctypes.POINTER(dptr),
            ctypes.POINTER(ctypes.c_longlong),
            dptr,
            ctypes.c_int,
        ]
        sizes = [ctypes.c_longlong() for _ in range(4)]
        getattr(lib, f"{name}_work")(*[ctypes.byref(v) for v in sizes])
        sz_arg, sz_res, sz_iw, sz_w = (int(v.value) for v in sizes)
        for i in range(fn.n_in()):
            if not fn.sparsity_in(i).is_dense():
                raise ValueError("only dense inputs are supported")
        for i in range(fn.n_out()):
            if not fn.sparsity_out(i).is_dense():
                raise ValueError("only dense outputs are supported")
        self.name = name
        self.shapes_in = [(fn.size1_in(i), fn.size2_in(i)) for i in range(fn.n_in())]
        self.shapes_out = [(fn.size1_out(i), fn.size2_out(i)) for i in range(fn.n_out())]
        self._arg = (dptr * max(sz_arg, len(self.shapes_in)))()
        self._res = (dptr * max(sz_res, len(self.shapes_out)))()
        self._iw = np.zeros(max(sz_iw, 1), np.int64)
        self._w = np.zeros(max(sz_w, 1))
        self._iw_p = self._iw.ctypes.data_as(ctypes.POINTER(ctypes.c_longlong))
        self._w_p = self._w.ctypes.data_as(dptr)
        self._dptr = dptr
        self._lib = lib  # keep the library loaded

    def __call__(self, *args: Any) -> Any:
        if len(args) != len(self.shapes_in):
            raise InvalidParameter(f"{self.name} arguments", len(args), f"{len(self.shapes_in)} arrays")
        keep = []
        for i, (a, (r, c)) in enumerate(zip(args, self.shapes_in, strict=True)):
            arr = np.asarray(a, dtype=np.float64)
            if arr.size == r and c > 1:  # one column repeated, as CasADi broadcasts mapped inputs
                arr = np.repeat(arr.reshape(r, 1), c, axis=1)
            if arr.size != r * c:
                raise InvalidParameter(f"{self.name} argument {i} size", arr.size, f"{r} x {c}")
            arr = np.asfortranarray(arr.reshape((r, c), order="F") if arr.shape != (r, c) else arr)
            keep.append(arr)
            self._arg[i] = arr.ctypes.data_as(self._dptr)
        outs = [np.empty(shape, order="F") for shape in self.shapes_out]
        for i, o in enumerate(outs):
            self._res[i] = o.ctypes.data_as(self._dptr)
        if self._f(self._arg, self._res, self._iw_p, self._w_p, 0) != 0:
            raise RuntimeError(f"{self.name} failed")
        return tuple(outs) if len(outs) > 1 else outs[0]


def _compile(fn: ca.Function) -> Any:
    """``fn`` compiled to C (CasADi code generation + the system C compiler), cached on disk under
    ``$HLIP_CODEGEN_DIR`` or ``~/.cache/hlip/codegen`` by a hash of the generated source, and wrapped as a
    :class:`NativeFunction`; ``fn`` itself (CasADi's virtual machine) if ``HLIP_NO_CODEGEN`` is set or
    no compiler works."""
    if os.environ.get("HLIP_NO_CODEGEN"):
        return fn
    cc = shutil.which(os.environ.get("CC", "cc")) or shutil.which("gcc")
    if cc is None:
        return fn
    try:
        cg = ca.CodeGenerator(f"{fn.name()}.c", {"with_header": False})
        cg.add(fn)
        code = cg.dump()
        digest = hashlib.sha1(code.encode()).hexdigest()[:16]
        root = Path(os.environ.get("HLIP_CODEGEN_DIR", Path.home() / ".cache" / "hlip" / "codegen"))
        root.mkdir(parents=True, exist_ok=True)
        so = root / f"{fn.name()}_{digest}.so"
        if not so.exists():
            with tempfile.TemporaryDirectory(dir=root) as tmp:
                c_file = Path(tmp) / f"{fn.name()}.c"
                c_file.write_text(code)
                out = Path(tmp) / so.name
                subprocess.run(
                    [cc, "-O2", "-shared", "-fPIC", str(c_file), "-o", str(out)],
                    check=True,
                    capture_output=True,
                    timeout=120,
                )
                os.replace(out, so)
        return NativeFunction(so, fn)
    except (OSError, subprocess.SubprocessError, RuntimeError, ValueError, AttributeError):
        return fn


def _limited_extension_function() -> ca.Function:
    """``(c, m) -> (e, grad e, Hessian e)``: the extension ``c`` limited to the margin ``m``, i.e.
    ``min(c, m)`` rounded by a quadratic blend over ``+-h`` around the corner with ``h = min(eps, m / 2)``
    (``eps`` = :data:`LEG_LIMIT_SMOOTHING`; ``e = c`` exactly for ``c <= m - h``, so a small extension,
    and the in-place ``c = 0``, is never altered). Derivatives by CasADi's AD."""
    c, m = ca.SX.sym("c"), ca.SX.sym("m")
    h = ca.fmin(LEG_LIMIT_SMOOTHING, 0.5 * ca.fmax(m, 1e-6))
    q = c - m + h
    e = ca.if_else(q <= 0.0, c, ca.if_else(q >= 2.0 * h, m, c - q * q / (4.0 * h)))
    cm = ca.vertcat(c, m)
    H, g = ca.hessian(e, cm)
    return ca.Function("limited_extension", [c, m], [e, g, H])


_LIMITED_EXTENSION = _limited_extension_function()


def limited_extension(c: float, margin: float) -> tuple[float, float, float]:
    """The vertical output's extension ``c`` [m] limited to ``margin`` [m] (:func:`_tracked_output`, the
    same rounded ``min``) and its partial derivatives ``(e, de/dc, de/dmargin)`` (numbers)."""
    e, g, _ = _LIMITED_EXTENSION(float(c), float(margin))
    ge = np.asarray(g, float).ravel()
    return float(e), float(ge[0]), float(ge[1])


def _tracked_output(
    X: Any, acc: Any, foot: Any, leg: int, w: Any, ref: tuple[Any, Any, Any], leg_max: float
) -> tuple[Any, Any, Any]:
    """The output of leg ``leg`` that the tracking law (seed Eq. 20) drives to ``L^d``, its rate, and the
    feed-forward that makes the output's second derivative equal ``L_ddot^d``.

    ``y = L - w c``: ``w = 0`` is the actuated length; ``w = 1`` the *vertical* length, the actuated
    length less the leg's excess over the mass height ``c = r - z`` (0 with the foot under the mass, as
    in the stepping-in-place gait), so the leg is extended by ``c``. The extension is limited to the
    leg range: ``c`` is replaced by ``e = min(c, leg_max - L^d)``, rounded (C1,
    :func:`_limited_extension_function`; exact ``c`` below the rounding), so the target ``L^d + e``
    stays below ``leg_max``. Rates follow by the chain rule: ``y_dot = L_dot - w e_dot``,
    ``L_ddot = y_ddot + w e_ddot`` with ``r_ddot = u . p_ddot + (|p_dot|^2 - r_dot^2) / r``
    from the mass acceleration ``acc`` (independent of ``L_ddot``). ``ref = (L^d, L_dot^d, L_ddot^d)``.
    Units: m, m/s, m/s^2."""
    r, ux, uz, r_dot, _, _ = leg_kinematics(X, foot, leg)
    v2 = X[2] * X[2] + X[3] * X[3]
    r_ddot = ux * acc[2] + uz * acc[3] + (v2 - r_dot * r_dot) / r
    c, c_d, c_dd = r - X[1], r_dot - X[3], r_ddot - acc[3]
    Ld, Ldd, Lddd = ref
    m, m_d, m_dd = leg_max - Ld, -Ldd, -Lddd  # margin of the target to the leg's upper limit
    e, e_c, H = _LIMITED_EXTENSION(c, m)  # value, gradient and Hessian in (c, m)
    e_d = e_c[0] * c_d + e_c[1] * m_d
    e_dd = e_c[0] * c_dd + e_c[1] * m_dd + H[0, 0] * c_d**2 + 2 * H[0, 1] * c_d * m_d + H[1, 1] * m_d**2
    y = X[4 + 2 * leg] - w * e
    yd = X[5 + 2 * leg] - w * e_d
    return y, yd, w * e_dd


def build_dynamics(
    params: ASLIPParams, chunk_sizes: tuple[int, ...] = (16, 64, 128, 256), *, compile: bool = True
) -> Dynamics:
    """Build the CasADi functions of :class:`Dynamics` for ``params``.

    With ``compile`` the simulator's ``step`` and ``chunks`` are compiled to C once and cached
    (:func:`_compile`, about 4x faster than CasADi's virtual machine); ``f``, ``f_raw`` and
    ``raw_forces`` stay SX functions (also used symbolically)."""
    X = ca.SX.sym("X", NX)
    U = ca.SX.sym("U", 2)
    feet = ca.SX.sym("feet", 2)
    contact = ca.SX.sym("contact", 2)
    xd, F = rhs_expression(params, X, U, feet, contact, clip=True)
    xd_raw, F_raw = rhs_expression(params, X, U, feet, contact, clip=False)
    f = ca.Function("aslip_f", [X, U, feet, contact], [xd, F])
    f_raw = ca.Function("aslip_f_raw", [X, U, feet, contact], [xd_raw, F_raw])
    raw = ca.vertcat(*[_raw_force(params, X, feet[i], i)[0] for i in range(2)])
    raw_forces = ca.Function("aslip_raw_forces", [X, feet], [raw])

    des = ca.SX.sym("des", 6)
    const = ca.SX.sym("const", NCONST)  # feet (2), contact (2), Kp, Kd, output weights (2), h
    feet_c, contact_c, gains, vert, h = const[0:2], const[2:4], const[4:6], const[6:8], const[8]
    acc = rhs_expression(params, X, ca.DM.zeros(2), feet_c, contact_c, clip=True)[0]
    u = []
    for i in range(2):
        Ld, Ldd, Lddd = des[3 * i], des[3 * i + 1], des[3 * i + 2]
        w = vert[i] * contact_c[i]
        y, yd, ydd_ff = _tracked_output(X, acc, feet_c[i], i, w, (Ld, Ldd, Lddd), params.leg_max)
        ui = Lddd + ydd_ff - gains[0] * (y - Ld) - gains[1] * (yd - Ldd)
        u.append(ca.fmin(ca.fmax(ui, -params.max_leg_accel), params.max_leg_accel))
    Uc = ca.vertcat(*u)

    def rhs(x: Any) -> Any:
        return rhs_expression(params, x, Uc, feet_c, contact_c, clip=True)[0]

    k1 = rhs(X)
    k2 = rhs(X + 0.5 * h * k1)
    k3 = rhs(X + 0.5 * h * k2)
    k4 = rhs(X + h * k3)
    Xn = X + h / 6.0 * (k1 + 2 * k2 + 2 * k3 + k4)
    Fn = ca.vertcat(*[_raw_force(params, Xn, feet_c[i], i)[0] for i in range(2)])
    step_s = ca.Function("aslip_rk4", [X, des, const], [Xn, Fn])
    sizes = tuple(sorted({int(n) for n in chunk_sizes}))
    if not sizes or sizes[0] < 1:
        raise InvalidParameter("chunk_sizes", chunk_sizes, "positive integers")
    chunks = {n: step_s.mapaccum(f"aslip_chunk{n}", n) for n in sizes}
    if compile:
        chunks = {n: _compile(c) for n, c in chunks.items()}
    flat = ca.SX.sym("flat", NX + 6 + NCONST)
    out = step_s(flat[:NX], flat[NX : NX + 6], flat[NX + 6 :])
    step = ca.Function("aslip_rk4_flat", [flat], [ca.vertcat(*out)])
    if compile:
        step = _compile(step)
    return Dynamics(params, f, f_raw, raw_forces, step, chunks, sizes)


def leg_forces(params: ASLIPParams, X: ArrayLike, feet: ArrayLike, contact: ArrayLike) -> FloatArray:
    """Unilateral leg forces [N] of states ``X`` (8 x n or 8) for feet (2) and contact flags (2)."""
    Xa = np.asarray(X, float)
    fa, ca_ = np.asarray(feet, float), np.asarray(contact, float)
    out = []
    for i in range(2):
        F, _, _ = _raw_force(params, Xa, fa[i], i)
        out.append(ca_[i] * np.maximum(F, 0.0))
    return np.array(out)


def energy(params: ASLIPParams, X: ArrayLike, feet: ArrayLike, contact: ArrayLike) -> FloatArray:
    """Mechanical energy [J]: kinetic + gravity + spring ``K s^2 / 2`` of the legs in contact.

    Conserved by the dynamics when ``D = 0`` and the leg lengths are constant (K(L) then constant) and
    every contact leg stays compressed (tests/test_aslip_model.py)."""
    Xa = np.asarray(X, float)
    fa, ca_ = np.asarray(feet, float), np.asarray(contact, float)
    E = 0.5 * params.m * (Xa[2] ** 2 + Xa[3] ** 2) + params.m * params.g * Xa[1]
    for i in range(2):
        _, _, _, _, s, _ = leg_kinematics(Xa, fa[i], i)
        E = E + ca_[i] * 0.5 * params.spring.stiffness(Xa[4 + 2 * i]) * s**2
    return np.asarray(E, float)


def polar_accelerations(
    params: ASLIPParams,
    r: tuple[float, float],
    q: tuple[float, float],
    r_dot: tuple[float, float],
    q_dot: tuple[float, float],
    F: tuple[float, float],
    dsp: bool,
) -> tuple[float, float, float, float]:
    """The Appendix's polar equations, written independently of :func:`rhs_expression` (for tests).

    Angles ``q_i`` [rad] from the vertical, positive with the mass ahead of the foot. Returns
    ``(r_ddot_1, q_ddot_1, r_ddot_2, q_ddot_2)`` (legs 1, 2 = indices 0, 1) [m/s^2, rad/s^2]; in SSP
    (``dsp=False``) only leg 1 carries force and the leg-2 values are NaN.
    """
    m, g = params.m, params.g
    (r1, r2), (q1, q2), (rd1, rd2), (qd1, qd2), (F1, F2) = r, q, r_dot, q_dot, F
    if not dsp:
        rdd1 = F1 / m - g * math.cos(q1) + r1 * qd1**2
        qdd1 = (-2 * qd1 * rd1 + g * math.sin(q1)) / r1
        return rdd1, qdd1, math.nan, math.nan
    rdd1 = (F1 + F2 * math.cos(q1 - q2)) / m - g * math.cos(q1) + r1 * qd1**2
    qdd1 = (-2 * qd1 * rd1 + g * math.sin(q1) - F2 / m * math.sin(q1 - q2)) / r1
    rdd2 = (F2 + F1 * math.cos(q1 - q2)) / m - g * math.cos(q2) + r2 * qd2**2
    qdd2 = (-2 * qd2 * rd2 + g * math.sin(q2) + F1 / m * math.sin(q1 - q2)) / r2
    return rdd1, qdd1, rdd2, qdd2
