"""Stepping-in-place gait of the aSLIP by direct collocation (seed Sec. III-B, Fig. 4(b)).

One step is an SSP (leg 0 in stance, leg 1 swinging) followed by a DSP (leg 1 leading, leg 0 trailing);
at the end the legs swap roles, so the gait is periodic up to the relabeling ``L_0 <-> L_1``.

Transcription: Hermite-Simpson collocation (compressed form) on ``n_ssp`` and ``n_dsp`` intervals of
equal length ``T/n`` per domain, with the input ``L_ddot`` held constant on each interval (so the leg
lengths are exact piecewise quadratics of time, which the controller reuses as ``L^d(t)``). The dynamics
are :func:`hlip.aslip.model.rhs_expression` (unclipped forces; admissibility is a constraint).

Constraints (seed: "admissible ground reaction forces, swing foot positions, ranges of domain
durations, zero walking speed and leg length ranges"):

* durations ``T_SSP`` in ``t_ssp_range``, ``T_DSP`` in ``t_dsp_range`` [s];
* stance forces ``F >= 0`` at every knot; the trailing leg's force is 0 at the end of the DSP (lift-off);
* swing foot: above the ground on the SSP knots (``|p - f_1| >= L_1``), at least ``clearance`` [m] above
  it at mid-swing, on the ground at the end of the SSP (``|p - f_1| = L_1``, touchdown);
* zero walking speed: the swing foot lands where the stance foot is (step length 0) and the state is
  periodic with relabeling, so the mass ends where it started, ``x(T) = x(0)``;
* leg lengths in ``[leg_min, leg_max]``, ``|L_ddot| <= max_leg_accel``, mean mass height in ``z_mean_range``.

Cost: the seed's "virtually consumed energy", ``sum_k h_k (L_ddot_0,k^2 + L_ddot_1,k^2)`` [m^2/s^3].
The gait is saved as JSON (:meth:`Gait.save`, default :data:`DEFAULT_GAIT_PATH`) and loaded with
:func:`load_gait`.
"""

from __future__ import annotations

import json
import math
import os
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import casadi as ca
import numpy as np
from numpy.typing import NDArray

from hlip.aslip.model import NX, ASLIPParams, ConstantLegSpring, rhs_expression
from hlip.errors import InvalidParameter, TrajOptFailed

__all__ = [
    "DEFAULT_GAIT_PATH",
    "DomainTrajectory",
    "Gait",
    "TrajOptConfig",
    "TrajOptResult",
    "default_gait_path",
    "load_gait",
    "optimize_stepping_in_place",
    "swap_legs",
]

FloatArray = NDArray[np.float64]

DEFAULT_GAIT_PATH = Path("~/.cache/hlip/aslip_gait.json")


def default_gait_path() -> Path:
    """Where the optimized gait is cached: ``$HLIP_CACHE_DIR/aslip_gait.json`` if that variable is set,
    else ``~/.cache/hlip/aslip_gait.json``."""
    root = os.environ.get("HLIP_CACHE_DIR")
    if root:
        return Path(root) / "aslip_gait.json"
    return DEFAULT_GAIT_PATH.expanduser()


def swap_legs(X: FloatArray) -> FloatArray:
    """State(s) with the two legs' (L, L_dot) exchanged (the periodicity relabeling)."""
    Y = np.array(X, float, copy=True)
    Y[4:6], Y[6:8] = X[6:8], X[4:6]
    return Y


@dataclass(frozen=True)
class TrajOptConfig:
    """Settings of the stepping-in-place optimization (SI units)."""

    n_ssp: int = 30
    n_dsp: int = 8
    t_ssp_range: tuple[float, float] = (0.3, 0.32)  # [s]
    t_dsp_range: tuple[float, float] = (0.02, 0.03)  # [s] (short DSP: docs/aslip.md, T_SSP trend)
    z_mean_range: tuple[float, float] = (0.96, 0.97)  # [m]
    clearance: float = 0.1  # [m], swing foot height at mid-swing
    initial_height: float = 0.9  # [m], the crude initial guess: constant mass height
    min_ssp_force: float = 0.0  # [-], SSP stance force >= min_ssp_force * m g
    ssp_force_band: float | None = 0.03  # [-], |F_stance - m g| <= band * m g in SSP (None: free)
    max_height_excursion: float | None = None  # [m], |z - z_mean| bound (None: free)
    max_iter: int = 1000
    tol: float = 1e-8

    def __post_init__(self) -> None:
        for name in ("n_ssp", "n_dsp"):
            v = getattr(self, name)
            if not (isinstance(v, int) and v >= 2):
                raise InvalidParameter(name, v, "an integer >= 2")
        for name in ("t_ssp_range", "t_dsp_range", "z_mean_range"):
            lo, hi = getattr(self, name)
            if not (0 < lo <= hi and math.isfinite(hi)):
                raise InvalidParameter(name, (lo, hi), "0 < low <= high, finite")
        if not self.clearance >= 0:
            raise InvalidParameter("clearance", self.clearance, ">= 0 [m]")


@dataclass(frozen=True)
class DomainTrajectory:
    """One domain of the gait on its collocation grid.

    Attributes:
        t: knot times from the start of the domain (n + 1) [s].
        X: states at the knots (8 x (n + 1)), legs indexed as in the optimization (leg 0 = SSP stance
            / DSP trailing, leg 1 = SSP swing / DSP leading).
        U: inputs L_ddot per interval (2 x n) [m/s^2].
        F: leg forces at the knots (2 x (n + 1)) [N] (0 for a leg not in contact).
    """

    t: FloatArray
    X: FloatArray
    U: FloatArray
    F: FloatArray

    @property
    def duration(self) -> float:
        """Duration of the domain [s]."""
        return float(self.t[-1])

    def to_json(self) -> dict[str, Any]:
        return {"t": self.t.tolist(), "X": self.X.tolist(), "U": self.U.tolist(), "F": self.F.tolist()}

    @staticmethod
    def from_json(d: dict[str, Any]) -> DomainTrajectory:
        return DomainTrajectory(*(np.asarray(d[k], float) for k in ("t", "X", "U", "F")))


@dataclass(frozen=True)
class Gait:
    """The optimized stepping-in-place gait: one SSP and one DSP (legs swap at the end).

    ``z0`` is the time-averaged mass height [m], used as the H-LIP's ``z0``; ``t_ssp``/``t_dsp`` [s] are
    the optimized domain durations, used as the H-LIP's ``T_SSP``/``T_DSP``.
    """

    ssp: DomainTrajectory
    dsp: DomainTrajectory
    mass: float
    cost: float
    meta: dict[str, Any] = field(default_factory=dict)

    @property
    def t_ssp(self) -> float:
        return self.ssp.duration

    @property
    def t_dsp(self) -> float:
        return self.dsp.duration

    @property
    def z0(self) -> float:
        """Time-averaged mass height over the step [m]."""
        area = np.trapezoid(self.ssp.X[1], self.ssp.t) + np.trapezoid(self.dsp.X[1], self.dsp.t)
        return float(area / (self.t_ssp + self.t_dsp))

    @property
    def initial_state(self) -> FloatArray:
        """State at the start of the SSP (leg 0 stance)."""
        return np.array(self.ssp.X[:, 0], float)

    def to_json(self) -> dict[str, Any]:
        return {
            "format": "hlip.aslip.gait/1",
            "t_ssp": self.t_ssp,
            "t_dsp": self.t_dsp,
            "z0": self.z0,
            "mass": self.mass,
            "cost": self.cost,
            "state_names": ["x", "z", "x_dot", "z_dot", "L0", "L_dot0", "L1", "L_dot1"],
            "ssp": self.ssp.to_json(),
            "dsp": self.dsp.to_json(),
            "meta": self.meta,
        }

    def save(self, path: str | os.PathLike[str] | None = None) -> Path:
        """Write the gait as JSON to ``path`` (default :func:`default_gait_path`); returns the path."""
        p = Path(path) if path is not None else default_gait_path()
        p.parent.mkdir(parents=True, exist_ok=True)
        tmp = p.with_suffix(p.suffix + f".tmp{os.getpid()}")
        tmp.write_text(json.dumps(self.to_json(), indent=1))
        tmp.replace(p)
        return p


def load_gait(path: str | os.PathLike[str] | None = None) -> Gait:
    """Load a gait written by :meth:`Gait.save` (default :func:`default_gait_path`)."""
    p = Path(path) if path is not None else default_gait_path()
    try:
        d = json.loads(Path(p).read_text())
    except (OSError, json.JSONDecodeError) as exc:
        raise InvalidParameter("gait file", str(p), f"a readable gait JSON ({exc})") from None
    if d.get("format") != "hlip.aslip.gait/1":
        raise InvalidParameter("gait file format", d.get("format"), "'hlip.aslip.gait/1'")
    return Gait(
        ssp=DomainTrajectory.from_json(d["ssp"]),
        dsp=DomainTrajectory.from_json(d["dsp"]),
        mass=float(d["mass"]),
        cost=float(d["cost"]),
        meta=dict(d.get("meta", {})),
    )


@dataclass(frozen=True)
class TrajOptResult:
    """Outcome of :func:`optimize_stepping_in_place`."""

    gait: Gait
    success: bool
    solve_time_s: float  # IPOPT wall time (without building the problem) [s]
    build_time_s: float  # time to build the NLP [s]
    iterations: int
    cost: float
    max_constraint_violation: float
    status: str


def optimize_stepping_in_place(
    params: ASLIPParams | None = None, config: TrajOptConfig | None = None, *, verbose: bool = False
) -> TrajOptResult:
    """Solve the stepping-in-place gait (module docstring) from a constant-height initial guess.

    Raises:
        TrajOptFailed: IPOPT did not reach an acceptable point (the message gives its status).
    """
    P = params if params is not None else ASLIPParams()
    C = config if config is not None else TrajOptConfig()
    t0 = time.perf_counter()
    opti = ca.Opti()
    Ts = opti.variable()
    Td = opti.variable()
    feet = ca.DM([0.0, 0.0])  # step length 0 (zero walking speed)
    Xs = opti.variable(NX, C.n_ssp + 1)
    Us = opti.variable(2, C.n_ssp)
    Xd = opti.variable(NX, C.n_dsp + 1)
    Ud = opti.variable(2, C.n_dsp)

    Xsym = ca.SX.sym("X", NX)
    Usym = ca.SX.sym("U", 2)
    csym = ca.SX.sym("c", 2)
    xdot, F = rhs_expression(P, Xsym, Usym, feet, csym, clip=False)
    f = ca.Function("f", [Xsym, Usym, csym], [xdot, F])

    cost: Any = 0
    z_area: Any = 0
    for X, U, T, n, contact in ((Xs, Us, Ts, C.n_ssp, [1, 0]), (Xd, Ud, Td, C.n_dsp, [1, 1])):
        h = T / n
        cvec = ca.DM(contact)
        for k in range(n):
            fk, Fk = f(X[:, k], U[:, k], cvec)
            fk1, _ = f(X[:, k + 1], U[:, k], cvec)
            Xm = 0.5 * (X[:, k] + X[:, k + 1]) + h / 8 * (fk - fk1)
            fm, _ = f(Xm, U[:, k], cvec)
            opti.subject_to(X[:, k + 1] - X[:, k] - h / 6 * (fk + 4 * fm + fk1) == 0)
            cost = cost + h * ca.sumsqr(U[:, k])
            z_area = z_area + h * 0.5 * (X[1, k] + X[1, k + 1])
        for k in range(n + 1):
            _, Fk = f(X[:, k], U[:, min(k, n - 1)], cvec)
            for i in range(2):
                if contact[i]:
                    lo = C.min_ssp_force * P.m * P.g if contact == [1, 0] else 0.0
                    opti.subject_to(Fk[i] >= lo)
                    if contact == [1, 0] and C.ssp_force_band is not None:
                        mg = P.m * P.g
                        opti.subject_to(
                            opti.bounded(-C.ssp_force_band * mg, Fk[i] - mg, C.ssp_force_band * mg)
                        )
        opti.subject_to(opti.bounded(P.leg_min, X[4, :], P.leg_max))
        opti.subject_to(opti.bounded(P.leg_min, X[6, :], P.leg_max))
        opti.subject_to(opti.bounded(-P.max_leg_accel, U[:], P.max_leg_accel))
        opti.subject_to(X[1, :] >= 0.3)

    # Swing foot (leg 1, foot at x = 0) in SSP: above ground, clearance mid-swing, touchdown at the end.
    def foot_gap(x: Any) -> Any:  # |p - f_1| - L_1 [m]: height of the swing foot tip for a vertical leg
        return ca.sqrt(x[0] ** 2 + x[1] ** 2) - x[6]

    for k in range(1, C.n_ssp):
        opti.subject_to(foot_gap(Xs[:, k]) >= 0)
    opti.subject_to(foot_gap(Xs[:, C.n_ssp // 2]) >= C.clearance)
    opti.subject_to(foot_gap(Xs[:, C.n_ssp]) == 0)
    # Impact map: X continuous (mass velocity and L_dot continuous).
    opti.subject_to(Xd[:, 0] == Xs[:, -1])
    # Lift-off of the trailing leg (leg 0) at the end of the DSP.
    _, Fend = f(Xd[:, -1], Ud[:, -1], ca.DM([1, 1]))
    opti.subject_to(Fend[0] == 0)
    # Periodicity with relabeling (step length 0: x continues unchanged).
    perm = [0, 1, 2, 3, 6, 7, 4, 5]
    opti.subject_to(Xs[:, 0] == Xd[perm, -1])
    opti.subject_to(opti.bounded(C.t_ssp_range[0], Ts, C.t_ssp_range[1]))
    opti.subject_to(opti.bounded(C.t_dsp_range[0], Td, C.t_dsp_range[1]))
    opti.subject_to(opti.bounded(C.z_mean_range[0], z_area / (Ts + Td), C.z_mean_range[1]))
    if C.max_height_excursion is not None:
        zm = z_area / (Ts + Td)
        for X in (Xs, Xd):
            opti.subject_to(opti.bounded(-C.max_height_excursion, X[1, :] - zm, C.max_height_excursion))
    opti.subject_to(Xs[0, 0] == 0)  # fix the horizontal translation (stance foot at 0)

    # Crude initial guess: constant mass height, static leg compression, swing leg retracted.
    spring = P.spring
    z_g = C.initial_height
    s_static = P.m * P.g / float(spring.stiffness(z_g))
    ts_g, td_g = np.mean(C.t_ssp_range), np.mean(C.t_dsp_range)
    opti.set_initial(Ts, ts_g)
    opti.set_initial(Td, td_g)
    for X, n in ((Xs, C.n_ssp), (Xd, C.n_dsp)):
        guess = np.zeros((NX, n + 1))
        guess[1] = z_g
        guess[4] = z_g + s_static
        guess[6] = z_g - 0.5 * C.clearance if X is Xs else z_g + 0.5 * s_static
        opti.set_initial(X, guess)
    opti.set_initial(Us, 0)
    opti.set_initial(Ud, 0)

    opti.minimize(cost)
    opts: dict[str, Any] = {"expand": True, "print_time": False}
    ipopt = {"print_level": 5 if verbose else 0, "max_iter": C.max_iter, "tol": C.tol, "sb": "yes"}
    opti.solver("ipopt", opts, ipopt)
    build_time = time.perf_counter() - t0
    t1 = time.perf_counter()
    sol: Any
    try:
        sol = opti.solve()
        ok = True
    except RuntimeError:
        sol = opti.debug
        ok = False
    solve_time = time.perf_counter() - t1
    stats = opti.stats()
    status = str(stats.get("return_status", "unknown"))
    iters = int(stats.get("iter_count", -1))
    if not ok and status not in ("Solved_To_Acceptable_Level",):
        raise TrajOptFailed(
            f"IPOPT status {status} after {iters} iterations; relax TrajOptConfig (durations, "
            "clearance, z_mean_range) or raise max_iter"
        )

    def domain(X: Any, U: Any, T: Any, n: int, contact: list[int]) -> DomainTrajectory:
        Xv = np.asarray(sol.value(X), float).reshape(NX, n + 1)
        Uv = np.asarray(sol.value(U), float).reshape(2, n)
        Tv = float(sol.value(T))
        Fv = np.zeros((2, n + 1))
        for k in range(n + 1):
            _, Fk = f(Xv[:, k], Uv[:, min(k, n - 1)], ca.DM(contact))
            Fv[:, k] = np.asarray(Fk, float).ravel()
        return DomainTrajectory(np.linspace(0.0, Tv, n + 1), Xv, Uv, Fv)

    ssp = domain(Xs, Us, Ts, C.n_ssp, [1, 0])
    dsp = domain(Xd, Ud, Td, C.n_dsp, [1, 1])
    g = np.asarray(sol.value(opti.g), float).ravel()
    lbg = np.asarray(sol.value(opti.lbg), float).ravel()
    ubg = np.asarray(sol.value(opti.ubg), float).ravel()
    viol = float(np.max(np.concatenate([[0.0], lbg - g, g - ubg])))
    cost_v = float(sol.value(cost))
    spring_desc = (
        {"K": spring.K, "D": spring.D} if isinstance(spring, ConstantLegSpring) else type(spring).__name__
    )
    meta = {
        "solver": "ipopt",
        "status": status,
        "iterations": iters,
        "solve_time_s": solve_time,
        "config": {k: getattr(C, k) for k in C.__dataclass_fields__},
        "spring": spring_desc,
        "leg_range": [P.leg_min, P.leg_max],
    }
    gait = Gait(ssp=ssp, dsp=dsp, mass=P.m, cost=cost_v, meta=meta)
    return TrajOptResult(gait, ok, solve_time, build_time, iters, cost_v, viol, status)
