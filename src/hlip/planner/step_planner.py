"""The H-LIP step planner in both planes (seed Sec. IV-B): desired step length and width.

* Step length (sagittal, x) and step width (coronal, y): the seed's smoothing construction
  ``l(t) = (1 - c(t)) l0 + c(t) l^d(t)`` with ``c`` a smoothstep from 0 to 1 over the first
  ``blend_fraction`` of SSP, ``l0`` the value at the start of SSP and ``l^d(t)`` the H-LIP stepping
  law evaluated continuously on the predicted pre-impact state.
* Coronal P1 (``cP1``): the P1 orbit has equal step widths ``v_y T`` on both stances (zero when
  stepping in place), which would put the feet on one line and make the legs collide. The cP1 law is
  applied to the coronal H-LIP state taken about a *virtual stance point* offset by
  ``cp1_virtual_offset_m`` toward the other foot (left stance: the left foot minus the offset in y);
  the actual foot placement adds the offset back on both ends, so the feet keep a nominal separation
  of twice the offset. The real COM dynamics pivot about the real foot, so in the law's coordinates
  the SSP has a constant lateral forcing ``lambda^2 * offset`` alternating with the stance. With
  ``cp1_pivot="foot"`` (default) the prediction is about the real foot and the forcing's known
  step-to-step effect moves the law's fixed point (:meth:`StepPlanner.pivot_bias`); with
  ``"virtual"`` it is ignored (the target then drifts within SSP and the foot lands ~5 cm short:
  docs/cassie.md, *Exact H-LIP realisation: diagnosis*).

Size: the planner keeps its numpy references next to their fast paths (the step law's, whose
compiled table it builds, and the model-error compensation's per-stance ``_correction`` next to
the touchdown path ``_corrections``, and the glue of the touchdown's compiled copy,
:mod:`hlip.planner.compensation_kernel`), so that a change of a law is made and tested in one place.
"""

from __future__ import annotations

import dataclasses
import math
from collections import deque
from collections.abc import Callable
from typing import get_args, get_type_hints

import numpy as np

from hlip.dynamics import step_to_step_matrices
from hlip.errors import InvalidParameter
from hlip.orbits import Stance, p2_orbit_from_step_width
from hlip.params import HLIPParams
from hlip.planner import compensation_kernel as ck
from hlip.planner.gait_params import GaitParams
from hlip.planner.step_law import N_PAR, step_law
from hlip.stepping import P1Stepping, P2Stepping, SteppingController

__all__ = ["StepPlanner", "median_floats"]

# the GaitParams options StepPlanner checks, with their choices from the fields' Literal types
_CHOICES: dict[str, tuple[str, ...]] = {
    key: get_args(get_type_hints(GaitParams)[key])
    for key in (
        "model_error",
        "model_error_average",
        "cp1_pivot",
        "step_rate_model",
        "touchdown_time",
        "model_error_map",
        "swing_length_ff",
        "swing_curvature",
        "swing_liftoff",
        "leg_target",
        "coronal_width_rule",
        "model_error_state",
    )
}


def _either(choices: tuple[str, ...]) -> str:
    """``"'a', 'b' or 'c'"``: the valid range of an :class:`InvalidParameter` message."""
    quoted = [f"'{c}'" for c in choices]
    return ", ".join(quoted[:-1]) + " or " + quoted[-1]


def _plane_controller(
    kind: str, params: HLIPParams, velocity: float, p2_width: float, gain_scale: float
) -> SteppingController:
    gain = gain_scale * params.deadbeat_gain
    if kind == "p1":
        return P1Stepping(params, velocity, gain)
    if kind == "p2":
        orbit = p2_orbit_from_step_width(params, velocity, p2_width)
        return P2Stepping(params, velocity, gain=gain, orbit=orbit)
    raise InvalidParameter("orbit", kind, "'p1' or 'p2'")


def median_floats(values: list[float]) -> float:
    """``float(np.median(values))`` on floats (``values`` is sorted in place): the middle value, or
    the mean of the middle two (their sum halved, as numpy's mean of two); NaN if any is NaN."""
    n = len(values)
    values.sort()
    if any(map(math.isnan, values)):
        return math.nan
    return values[n // 2] if n % 2 else (values[n // 2 - 1] + values[n // 2]) / 2.0


def _mean(values: list[float]) -> float:
    """``np.mean`` over the first axis on floats: the values summed in order from the first, then
    divided by their count (numpy's reduction over the outer axis; tests/test_compensation_fast.py)."""
    s = values[0]
    for x in values[1:]:
        s += x
    return s / len(values)


def _average(window: deque[np.ndarray], avg: Callable[[list[float]], float]) -> list[float]:
    """``avg`` of each entry over the window's arrays (``np.median`` / ``np.mean`` with ``axis=0`` of
    the stacked window), flattened."""
    return [avg(list(col)) for col in zip(*[a.ravel().tolist() for a in window], strict=True)]


# the gufunc np.linalg.solve calls for a vector right-hand side, without its wrapper (~3 us less);
# None on a numpy without it (then np.linalg.solve)
_SOLVE1 = getattr(getattr(np.linalg, "_umath_linalg", None), "solve1", None)


def _solve(M: np.ndarray, b: np.ndarray) -> np.ndarray:
    """``np.linalg.solve(M, b)`` for a float64 matrix and vector: the same LAPACK routine, hence the
    same floats; a singular ``M`` (a non-finite answer) goes through ``np.linalg.solve`` to raise."""
    if _SOLVE1 is not None:
        with np.errstate(all="ignore"):
            z = _SOLVE1(M, b, signature="dd->d")
        if np.isfinite(z).all():
            return z
    return np.linalg.solve(M, b)


class StepPlanner:
    """H-LIP stepping in both planes: desired step length (x) and step width (y) from the COM state.

    The sagittal state is ``x = COM_x - stance foot centre_x``; the coronal one is
    ``y = COM_y - stance point_y`` with the stance point the foot centre (cP2) or the virtual stance
    point (cP1, see the module docstring).
    """

    def __init__(self, gp: GaitParams, sagittal: str, coronal: str, velocity: tuple[float, float]) -> None:
        self.gp = gp
        self.sagittal_kind = sagittal
        self.coronal_kind = coronal
        self.params = gp.hlip()
        for key, choices in _CHOICES.items():
            if getattr(gp, key) not in choices:
                raise InvalidParameter(key, getattr(gp, key), _either(choices))
        for key in ("touchdown_window", "touchdown_window_off"):
            n_td = getattr(gp, key)
            if not (isinstance(n_td, int) and n_td >= 1):
                raise InvalidParameter(key, n_td, "an integer >= 1")
        A, B = step_to_step_matrices(self.params)
        self._A, self._B = A, B[:, 0]
        eye = np.eye(2)
        # period-2 fixed-point shift: [X_L; X_R] with X_R = A X_L + B u_L + w_R, X_L = A X_R + B u_R + w_L
        self._M = np.block([[-A, eye], [eye, -A]])
        n = max(int(gp.model_error_window), 1)
        self._ck: ck.CompiledCompensation | None = None  # the compiled touchdown path (below)
        self._w = {s: deque(maxlen=n) for s in Stance}
        self._d = {s: deque(maxlen=n) for s in Stance}
        self._last_td: tuple[Stance, np.ndarray, list[float]] | None = None
        self._t_ssp = {s: deque(maxlen=self.touchdown_window) for s in Stance}
        self._t_end = {s: self.params.t_ssp for s in Stance}
        self._corr = {s: np.zeros(2) for s in Stance}
        self._shift = {s: np.zeros(2) for s in Stance}
        # the compiled step law's constants (hlip.planner.step_law), rebuilt when they change
        self.law_table = np.zeros(N_PAR)
        # when the step rate may be nonzero, per stance (time in SSP [s]; _refresh_rate_onset)
        self.rate_onset_s: dict[Stance, float] = {}
        self._compiled = False
        self._law_head: tuple[SteppingController, SteppingController, list[float], list[list[float]]] | None
        self._law_head = None  # the table's entries that follow the laws alone (_refresh_law_table)
        # the compensation's pieces that change only with the horizons or the orbits (_corrections)
        self._map_cache: dict[float, tuple[np.ndarray, np.ndarray]] = {}
        self._block_cache: dict[tuple[int, int], np.ndarray] = {}
        self._residual_cache: dict[tuple[int, int, int], tuple[np.ndarray, np.ndarray]] = {}
        # the touchdown path compiled (hlip.planner.compensation_kernel) where the planner is this
        # class's and numpy's BLAS is found; its arrays then hold the windows, corrections, shifts
        lib = ck.numpy_blas() if self._touchdown_compilable() else None
        if lib is not None:
            self._ck = ck.CompiledCompensation(self, lib)
        self.set_velocity(velocity)

    #: False in a subclass: the touchdown path in Python (the compiled path's reference)
    compiled_touchdown = True

    def _touchdown_compilable(self) -> bool:
        """Whether :func:`hlip.planner.compensation_kernel.touchdown` is this planner's touchdown
        path: the class's :attr:`compiled_touchdown`, and none of the methods it replaces or reads
        overridden."""
        cls = type(self)
        names = (
            "record_touchdown", "_corrections", "_correction", "_refresh_law_table", "_refresh_rate_onset",
            "expected_ssp_s", "_map", "law_input", "_predict", "coronal_state", "coronal_offset_m",
            "pivot_bias", "_orbit_pre", "_orbit_step", "reset_model_error", "desired_steps",
            "desired_step_rates", "plane_realised", "set_velocity",
        )  # fmt: skip
        return cls.compiled_touchdown and all(getattr(cls, k) is getattr(StepPlanner, k) for k in names)

    @property
    def touchdown_compiled(self) -> bool:
        """Whether :meth:`record_touchdown` runs the compiled kernel (False: the Python path)."""
        return self._ck is not None

    # the windows per stance: the Python path's deques, or the compiled path's rings as deques (copies)
    @property
    def _w(self) -> dict[Stance, deque[np.ndarray]]:
        c = self._ck
        return self._wq if c is None else dict(zip(Stance, c.windows()[0], strict=True))

    @_w.setter
    def _w(self, value: dict[Stance, deque[np.ndarray]]) -> None:
        self._wq = value

    # the corrections and fixed-point shifts per stance: the Python path's arrays, or read-only
    # views of the compiled path's (the kernel writes them)
    @property
    def _corr(self) -> dict[Stance, np.ndarray]:
        c = self._ck
        return self._corr_py if c is None else c.corr

    @_corr.setter
    def _corr(self, value: dict[Stance, np.ndarray]) -> None:
        self._corr_py = value

    @property
    def _shift(self) -> dict[Stance, np.ndarray]:
        c = self._ck
        return self._shift_py if c is None else c.shift

    @_shift.setter
    def _shift(self, value: dict[Stance, np.ndarray]) -> None:
        self._shift_py = value

    @property
    def _d(self) -> dict[Stance, deque[np.ndarray]]:
        c = self._ck
        return self._dq if c is None else dict(zip(Stance, c.windows()[1], strict=True))

    @_d.setter
    def _d(self, value: dict[Stance, deque[np.ndarray]]) -> None:
        self._dq = value

    @property
    def _t_ssp(self) -> dict[Stance, deque[float]]:
        c = self._ck
        return self._tq if c is None else dict(zip(Stance, c.windows()[2], strict=True))

    @_t_ssp.setter
    def _t_ssp(self, value: dict[Stance, deque[float]]) -> None:
        self._tq = value

    def _touchdown_kernel(
        self, s: int, state: tuple[float, ...], steps: tuple[float, ...], dur: float | None, full: bool
    ) -> None:
        """Run :func:`hlip.planner.compensation_kernel.touchdown` (``full`` False: the corrections
        and the law table only), adding the horizon maps it misses, then the horizons and the rate's
        onsets to the planner's dicts."""
        c = self._ck
        assert c is not None
        td, ti, mp, law = c.td, c.ti, c.mp, self.law_table
        x, vx, y, vy = state
        r0, r1, c0, c1 = steps
        has = dur is not None
        d = float(dur) if dur is not None else 0.0
        add, ch, sh = False, 0.0, 0.0
        while True:
            code = c.call(td, ti, mp, law, s, x, vx, y, vy, r0, r1, c0, c1, d, has, full, add, ch, sh)
            if code < 2:
                break
            # the map of the missing horizon (_map's step_to_step_matrices): numpy's cosh and sinh
            # of lambda T here, the rest in the kernel
            lt = self.params.lam * td.item(ck.TD_MISS)
            add, ch, sh = True, float(np.cosh(lt)), float(np.sinh(lt))
            full = full and code == 2
        if code == 1:
            raise np.linalg.LinAlgError("Singular matrix")
        te, ro = self._t_end, self.rate_onset_s
        te[Stance.LEFT], te[Stance.RIGHT] = td.item(ck.TD_TEND), td.item(ck.TD_TEND + 1)
        ro[Stance.LEFT], ro[Stance.RIGHT] = td.item(ck.TD_ONSET), td.item(ck.TD_ONSET + 1)

    def set_velocity(self, velocity: tuple[float, float]) -> None:
        """Switch both planes to the orbits of ``velocity`` = (vx, vy) [m/s]."""
        self.velocity = (float(velocity[0]), float(velocity[1]))
        gp = self.gp
        self._widen = self.nominal_width_m(self.velocity[1]) - gp.coronal_step_width_m
        self.sagittal = _plane_controller(
            self.sagittal_kind, self.params, self.velocity[0], gp.sagittal_p2_asymmetry_m, gp.gain_scale
        )
        self.coronal = _plane_controller(
            self.coronal_kind,
            self.params,
            self.velocity[1],
            gp.coronal_step_width_m + self._widen,
            gp.gain_scale * gp.coronal_gain_scale,
        )
        # the laws are affine in the pre-impact state: u = u*_s + Kv (X - X*_s); Kv per plane
        self._kv = np.array(
            [
                [
                    float(c.step_length(1.0, 0.0) - c.step_length(0.0, 0.0)),
                    float(c.step_length(0.0, 1.0) - c.step_length(0.0, 0.0)),
                ]
                for c in (self.sagittal, self.coronal)
            ]
        )
        self._residual_cache.clear()  # the orbit's residuals on the horizon maps follow the orbits
        if self._ck is not None:
            self._ck.set_constants(self)
            self._touchdown_kernel(0, (0.0,) * 4, (0.0,) * 4, None, False)
        else:
            self._corrections()
        self._refresh_law_table()

    def set_command(self, sagittal: str, coronal: str, velocity: tuple[float, float]) -> None:
        """Switch the orbit kinds ("p1" / "p2" per plane) and the velocity at once (e.g. the
        interactive viewer's keys); a no-op when nothing changes."""
        if (sagittal, coronal, tuple(velocity)) == (self.sagittal_kind, self.coronal_kind, self.velocity):
            return
        for name, kind in (("sagittal", sagittal), ("coronal", coronal)):
            if kind not in ("p1", "p2"):
                raise InvalidParameter(name, kind, "'p1' or 'p2'")
        self.sagittal_kind, self.coronal_kind = sagittal, coronal
        self.set_velocity(velocity)

    # ------------------------------------------------------------ model-error compensation
    def record_touchdown(
        self,
        stance: Stance,
        state: tuple[float, float, float, float],
        realised_step: tuple[float, float],
        commanded_step: tuple[float, float],
        ssp_duration_s: float | None = None,
    ) -> None:
        """Feed one touchdown (end of ``stance``'s SSP) to the model-error estimate.

        ``state`` = (x, vx, y, vy): the measured pre-impact H-LIP state (as :meth:`desired_steps` takes
        it, y about the stance foot centre); ``realised_step``: the new pivot minus the old one (x: ankle
        to ankle, y: foot centre to foot centre) at touchdown; ``commanded_step``: the desired step of
        the swing-foot output at touchdown. Both steps foot to foot [m]. ``ssp_duration_s``: how long
        the SSP that ended lasted [s] (for :meth:`expected_ssp_s`; None: not recorded).

        The robot's step-to-step map is the H-LIP's plus an error (Xiong & Ames 2021):
        ``X_{k+1} = A X_k + B u_k + w``. The residual ``w = X_{k+1} - A X_k - B u_k`` (realised u_k) is
        kept per plane and per stance of the SSP that produced ``X_{k+1}``; ``d = realised -
        commanded`` per stance of the step. See :meth:`correction`.

        The compiled kernel :func:`hlip.planner.compensation_kernel.touchdown` where it applies
        (:attr:`touchdown_compiled`; the same floats, tests/test_compensation_kernel.py), else the
        Python path below (its reference).
        """
        if self._ck is not None:
            steps = (realised_step[0], realised_step[1], commanded_step[0], commanded_step[1])
            self._touchdown_kernel(int(stance), state, steps, ssp_duration_s, True)
            return
        off = self.coronal_offset_m(stance) - self.coronal_offset_m(stance.other)
        if self.gp.model_error_state == "law-input" and ssp_duration_s is not None:
            X = self.law_input(state, float(ssp_duration_s), stance)
        else:
            X = np.array([[state[0], state[1]], [self.coronal_state(state[2], stance), state[3]]])
        # on floats (numpy's elementwise operations, in its order); A @ X0 stays numpy's (its BLAS)
        u = [float(realised_step[0]), float(realised_step[1] - off)]  # coronal: virtual to virtual
        uc = [float(commanded_step[0]), float(commanded_step[1] - off)]
        last = self._last_td
        if last is not None and last[0] is stance.other:
            _, X0, u0 = last
            # per plane, the map of the horizon this SSP's law predicted to (before it is updated)
            Xl = X.tolist()
            w = []
            for p in range(2):
                A, B = self._map(stance, p)
                g, b = (A @ X0[p]).tolist(), B.tolist()
                w.append([Xl[p][0] - g[0] - b[0] * u0[p], Xl[p][1] - g[1] - b[1] * u0[p]])
            self._w[stance].append(np.array(w))
        self._d[stance].append(np.array([u[0] - uc[0], u[1] - uc[1]]))
        self._last_td = (stance, X, u)
        if ssp_duration_s is not None:
            self._t_ssp[stance].append(float(ssp_duration_s))
            d = self._t_ssp[stance]
            if (self.realised_horizon or self.plane_realised(0)) and len(d) == d.maxlen:
                self._t_end[stance] = min(median_floats(list(d)), self.params.t_ssp)
        self._corrections()
        self._refresh_law_table()

    def law_input(
        self, state: tuple[float, float, float, float], t_in_ssp_s: float, stance: Stance
    ) -> np.ndarray:
        """The pre-impact state the step law acts on at ``t_in_ssp_s`` (rows sagittal / coronal,
        [position, velocity]; the law's coordinates): ``state`` = (x, vx, y, vy) as
        :meth:`desired_steps` takes it, predicted along the LIP flow (seed Eq. 3) to the horizon
        :meth:`expected_ssp_s` (the state itself at or past it), about the real foot and then
        expressed about the virtual point for cP1 with ``cp1_pivot="foot"``, as :meth:`desired_steps`
        does. With ``model_error_state="law-input"`` the compensation's residual and fixed point
        refer to this state, so that at a steady state of the estimate the law's steps are the
        orbit's whatever the touchdown time (docs/cassie.md, issue 9 (f))."""
        xp, vxp = self._predict(state[0], state[1], t_in_ssp_s, stance, 0)
        if self.foot_pivot or (self.coronal_kind == "p1" and self.gp.cp1_predict_about_foot):
            yp, vyp = self._predict(state[2], state[3], t_in_ssp_s, stance, 1)
            yp = self.coronal_state(yp, stance)
        else:
            yp, vyp = self._predict(self.coronal_state(state[2], stance), state[3], t_in_ssp_s, stance, 1)
        return np.array([[xp, vxp], [yp, vyp]])

    def reset_model_error(self) -> None:
        """Forget the model-error estimates."""
        if self._ck is not None:
            self._ck.reset()
            self._t_end = {s: self.params.t_ssp for s in Stance}
            self._touchdown_kernel(0, (0.0,) * 4, (0.0,) * 4, None, False)
            self._refresh_law_table()
            return
        for q in (*self._w.values(), *self._d.values()):
            q.clear()
        for t in self._t_ssp.values():
            t.clear()
        self._t_end = {s: self.params.t_ssp for s in Stance}
        self._last_td = None
        self._corrections()
        self._refresh_law_table()

    def model_error(self) -> dict[str, list[float]]:
        """Current estimates (for logging): w per stance (per plane: [position, velocity]) and d."""
        out: dict[str, list[float]] = {}
        for st in Stance:
            name = "left" if st is Stance.LEFT else "right"
            w = np.mean(self._w[st], axis=0) if self._w[st] else np.zeros((2, 2))
            d = np.mean(self._d[st], axis=0) if self._d[st] else np.zeros(2)
            out[f"w_{name}"] = [float(x) for x in w.ravel()]
            out[f"d_{name}"] = [float(x) for x in d]
        return out

    @property
    def touchdown_window(self) -> int:
        """SSPs of the same stance in the realised horizon's median (:meth:`expected_ssp_s`):
        ``touchdown_window`` with the compensation, ``touchdown_window_off`` with
        ``model_error="off"`` (docs/cassie.md, *Envelope*, *The horizon's window*)."""
        gp = self.gp
        return gp.touchdown_window_off if gp.model_error == "off" else gp.touchdown_window

    @property
    def realised_horizon(self) -> bool:
        """Whether the step law predicts to the realised touchdown (``touchdown_time="realised"``, or
        ``"auto"`` with ``model_error="off"``; :meth:`expected_ssp_s`)."""
        tt = self.gp.touchdown_time
        return tt == "realised" or (tt == "auto" and self.gp.model_error == "off")

    def plane_realised(self, plane: int) -> bool:
        """Whether ``plane``'s law (0 sagittal, 1 coronal) predicts to the realised touchdown:
        :attr:`realised_horizon`, or the sagittal plane with ``touchdown_time="sagittal"`` (the
        coronal plane then as ``"auto"``; docs/cassie.md, *Speed*)."""
        return self.realised_horizon or (plane == 0 and self.gp.touchdown_time == "sagittal")

    def expected_ssp_s(self, stance: Stance, plane: int = 0) -> float:
        """When ``stance``'s SSP is expected to end [s]: the horizon the step law predicts the
        pre-impact state to (:meth:`desired_steps`).

        ``touchdown_time="nominal"``: T_SSP. ``"realised"``: ``min(T_SSP, median of the last N realised
        durations of this stance's SSP)`` (N: :attr:`touchdown_window`), T_SSP until the window is full (the
        first steps from standing last up to 0.41 s). The stepping law is a law on the *pre-impact* state
        (seed Eq. 15): the foot lands where the law says for the state predicted at the horizon, and the
        touchdown comes when the swing foot reaches the floor, 5-25 ms off T_SSP on Cassie and differently per
        stance (docs/cassie.md, issue 9 (c)). A touchdown *before* the horizon applies the law to a state the
        robot does not have (on the H-LIP, SSPs of 0.335 s instead of 0.35 s give (0.173, -0.216) m/s for the
        command (0.2, -0.25) with the T_SSP horizon, (0.196, -0.245) with the realised one:
        tests/test_cassie_touchdown_time.py). A touchdown *after* T_SSP needs no horizon: past T_SSP the law
        acts on the current state, hence the cap (a horizon beyond the touchdown also destabilises: the
        closed-loop stride map's spectral radius grows from 0 to 0.85 for a horizon 40 ms past the touchdown).
        ``"auto"``: realised with ``model_error="off"``, nominal with the compensation. ``"realised"`` is the
        default with the compensation too since its residual refers to the horizon's map (:meth:`_map`,
        ``model_error_map="horizon"``): on the T_SSP map the compensation with the realised horizon overshot
        gait 3 and diverged on sP2-cP1 (0.6, 0.2) (docs/cassie.md, (e)). ``"sagittal"``: realised in the
        sagittal ``plane`` (0), as ``"auto"`` in the coronal one (1).
        """
        return self._t_end[stance] if self.plane_realised(plane) else self.params.t_ssp

    def _predict(
        self, x: float, v: float, t_in_ssp_s: float, stance: Stance, plane: int
    ) -> tuple[float, float]:
        """Pre-impact (position, velocity) predicted along the LIP flow (seed Eq. 3) from the state at
        ``t_in_ssp_s`` to ``plane``'s :meth:`expected_ssp_s` (the current state past it)."""
        tau = max(self.expected_ssp_s(stance, plane) - t_in_ssp_s, 0.0)
        lam = self.params.lam
        c, sh = math.cosh(lam * tau), math.sinh(lam * tau)
        return c * x + sh / lam * v, lam * sh * x + c * v

    @property
    def foot_pivot(self) -> bool:
        """Whether the cP1 law accounts for the COM pivoting about the real foot (``cp1_pivot="foot"``)."""
        return self.coronal_kind == "p1" and self.gp.cp1_pivot == "foot"

    def pivot_bias(self, stance: Stance) -> np.ndarray:
        """Known coronal step-to-step bias (y [m], vy [m/s]) of ``stance``'s SSP in the law's (virtual
        point) coordinates: the COM falls about the real foot, ``y = y_v + o`` with ``o`` the virtual
        point minus the foot (:meth:`coronal_offset_m`), so ``yddot_v = lam^2 (y_v + o)`` and over T_SSP
        the pre-impact state gains
        ``w = o (cosh(lam T) - 1, lam sinh(lam T))`` (seed Eq. 3 with a constant forcing). Zero for cP2
        and for ``cp1_pivot="virtual"``."""
        if not self.foot_pivot:
            return np.zeros(2)
        lam, T = self.params.lam, self.params.t_ssp
        o = self.coronal_offset_m(stance)
        return o * np.array([math.cosh(lam * T) - 1.0, lam * math.sinh(lam * T)])

    def fixed_point_shift(self, stance: Stance) -> np.ndarray:
        """(dy, dvy) of the coronal pre-impact fixed point of ``stance`` moved by the known pivot bias
        (:meth:`pivot_bias`) and, when the compensation is on, the estimated residuals."""
        return self._shift[stance]

    def correction(self, stance: Stance) -> np.ndarray:
        """The current step correction (x, y) [m] for a step from ``stance`` (see :meth:`_correction`;
        updated at each :meth:`record_touchdown`)."""
        return self._corr[stance]

    def _correction(self, stance: Stance) -> np.ndarray:
        """Step correction (x, y) [m] of the model-error compensation for a step from ``stance``.

        With the per-stance window averages (``model_error_average``) of the residuals ``w_L, w_R``
        the robot's period-2 fixed point under the H-LIP orbit steps ``u*_L, u*_R`` moves by ``dX``
        solving ``dX_R = A dX_L + w_R``, ``dX_L = A dX_R + w_L``; the stepping law about the moved
        fixed point is ``u = u*_s + Kv (X - X*_s - dX_s) = law(X) - Kv dX_s``, which makes the
        realised steps (hence the mean velocity, = sum of steps / time) those of the orbit.
        ``"w+step"`` also subtracts the average placement error ``d_s`` so that the realised step,
        not the commanded one, is ``u``.
        Zero until both stances have two residuals, except for cP1 with ``cp1_pivot="foot"``, where
        the known pivot bias (:meth:`pivot_bias`) stands in for w before that and with ``"off"`` (it
        is the law's model of the real pivot, not an estimate).
        """
        mode = self.gp.model_error
        avg = np.median if self.gp.model_error_average == "median" else np.mean
        # prior: the known pivot bias (zero unless cp1_pivot="foot"); the measured residuals include it
        wl = np.zeros((2, 2))
        wr = np.zeros((2, 2))
        wl[1], wr[1] = self.pivot_bias(Stance.LEFT), self.pivot_bias(Stance.RIGHT)
        estimated = mode != "off" and len(self._w[Stance.LEFT]) >= 2 and len(self._w[Stance.RIGHT]) >= 2
        if estimated:
            wl = avg(np.array(self._w[Stance.LEFT]), axis=0)
            wr = avg(np.array(self._w[Stance.RIGHT]), axis=0)
        elif not self.foot_pivot:
            self._shift[stance] = np.zeros(2)
            return np.zeros(2)
        corr = np.zeros(2)
        for p in range(2):
            (al, bl), (ar, br) = self._map(Stance.LEFT, p), self._map(Stance.RIGHT, p)
            M = self._M if al is self._A and ar is self._A else np.block([[-ar, np.eye(2)], [np.eye(2), -al]])
            # the orbit's own residual on the horizon map (zero on the nominal one): X* is the T_SSP
            # orbit's, r_s = A_s X*_prev + B_s u*_prev - X*_s (docs/cassie.md, issue 9 (e))
            r = {
                st: a @ self._orbit_pre(p, st.other)
                + b * self._orbit_step(p, st.other)
                - self._orbit_pre(p, st)
                for st, a, b in ((Stance.LEFT, al, bl), (Stance.RIGHT, ar, br))
                if a is not self._A
            }
            rr, rl = r.get(Stance.RIGHT, np.zeros(2)), r.get(Stance.LEFT, np.zeros(2))
            z = np.linalg.solve(M, np.concatenate([wr[p] + rr, wl[p] + rl]))
            dX = z[:2] if stance is Stance.LEFT else z[2:]
            corr[p] = -float(self._kv[p] @ dX)
            if p == 1:
                self._shift[stance] = dX.copy()
        if estimated and mode == "w+step" and self._d[stance]:
            corr -= avg(np.array(self._d[stance]), axis=0)
        return corr

    def _corrections(self) -> None:
        """Both stances' :meth:`_correction` and fixed-point shift at once, into ``_corr`` and
        ``_shift``: the same operations on the same floats, bit for bit
        (tests/test_compensation_fast.py), without what the two stances share done twice (the
        window averages, the period-2 solve of each plane) and with what changes only with the
        horizons or the orbits kept (the horizon maps, the period-2 matrix, the orbit's residuals);
        the averages on floats (:func:`median_floats`, :func:`_mean`: numpy's values). The touchdown
        tick's cost (docs/cassie.md, *Performance*, seventh round)."""
        mode = self.gp.model_error
        avg = median_floats if self.gp.model_error_average == "median" else _mean
        left, right = Stance.LEFT, Stance.RIGHT
        estimated = mode != "off" and len(self._w[left]) >= 2 and len(self._w[right]) >= 2
        if not estimated and not self.foot_pivot:
            self._corr = {left: np.zeros(2), right: np.zeros(2)}
            self._shift = {left: np.zeros(2), right: np.zeros(2)}
            return
        if estimated:
            wl, wr = _average(self._w[left], avg), _average(self._w[right], avg)  # [p0, v0, p1, v1]
        else:
            wl = [0.0, 0.0, *self.pivot_bias(left).tolist()]
            wr = [0.0, 0.0, *self.pivot_bias(right).tolist()]
        cl, cr = [0.0, 0.0], [0.0, 0.0]
        kv = self._kv
        for p in range(2):
            (al, bl), (ar, br) = self._map(left, p), self._map(right, p)
            key = (id(al), id(ar))
            M = self._block_cache.get(key)
            if M is None:
                M = (
                    self._M
                    if al is self._A and ar is self._A
                    else np.block([[-ar, np.eye(2)], [np.eye(2), -al]])
                )
                self._block_cache[key] = M
            rr_rl = self._residual_cache.get((p, *key))
            if rr_rl is None:
                r = {
                    st: a @ self._orbit_pre(p, st.other)
                    + b * self._orbit_step(p, st.other)
                    - self._orbit_pre(p, st)
                    for st, a, b in ((left, al, bl), (right, ar, br))
                    if a is not self._A
                }
                rr_rl = (r.get(right, np.zeros(2)).tolist(), r.get(left, np.zeros(2)).tolist())
                self._residual_cache[(p, *key)] = rr_rl
            rr, rl = rr_rl
            rhs = [wr[2 * p] + rr[0], wr[2 * p + 1] + rr[1], wl[2 * p] + rl[0], wl[2 * p + 1] + rl[1]]
            z = _solve(M, np.array(rhs))
            dl, dr = z[:2], z[2:]
            cl[p] = -float(kv[p] @ dl)  # (numpy's dot: its BLAS may fuse the multiply-add)
            cr[p] = -float(kv[p] @ dr)
            if p == 1:
                self._shift = {left: dl.copy(), right: dr.copy()}
        if estimated and mode == "w+step":
            for c, st in ((cl, left), (cr, right)):
                if self._d[st]:
                    dm = _average(self._d[st], avg)
                    c[0], c[1] = c[0] - dm[0], c[1] - dm[1]
        self._corr = {left: np.array(cl), right: np.array(cr)}

    def _map(self, stance: Stance, plane: int) -> tuple[np.ndarray, np.ndarray]:
        """(A, B) of ``plane``'s step-to-step map into ``stance``'s pre-impact state (seed Eq. 3-4)
        that the compensation refers to: the nominal T_SSP map, or (``model_error_map="horizon"``)
        the map with ``stance``'s SSP lasting ``plane``'s horizon :meth:`expected_ssp_s`, the
        duration the law predicts to; the same object as the nominal map when the horizon is T_SSP."""
        t_end = self.expected_ssp_s(stance, plane)
        if self.gp.model_error_map == "nominal" or t_end == self.params.t_ssp:
            return self._A, self._B
        hit = self._map_cache.get(t_end)  # a pure function of the horizon: computed once per value
        if hit is None:
            if len(self._map_cache) >= 64:  # (a bounded cache; the objects keyed by id go with it)
                for c in (self._map_cache, self._block_cache, self._residual_cache):
                    c.clear()
            A, B = step_to_step_matrices(dataclasses.replace(self.params, t_ssp=t_end))
            hit = self._map_cache[t_end] = (A, B[:, 0])
            for a in hit:
                a.flags.writeable = False
        return hit

    def _orbit_pre(self, plane: int, stance: Stance) -> np.ndarray:
        """The orbit's pre-impact state (position [m], velocity [m/s]) of ``stance`` in ``plane``
        (0 sagittal, 1 coronal; the law's coordinates)."""
        b = (self.sagittal, self.coronal)[plane].orbit.stance(stance)
        return np.array([b.x_pre, b.v_pre])

    def _orbit_step(self, plane: int, stance: Stance) -> float:
        """The orbit's step [m] at the end of ``stance``'s SSP in ``plane`` (the law's coordinates)."""
        return float((self.sagittal, self.coronal)[plane].orbit.stance(stance).step_length)

    def nominal_width_m(self, vy_m_s: float) -> float:
        """The coronal orbit's nominal step width w [m] for the lateral command ``vy_m_s``: the cP2
        orbit steps ``vy T -+ w`` (T = T_SSP + T_DSP), and cP1's feet keep the virtual points'
        separation, which widens by the same amount (:meth:`coronal_offset_m`).

        ``coronal_width_rule="constant"`` (default): ``coronal_step_width_m``. ``"margin"``:
        ``max(coronal_step_width_m, |vy| T + min_step_width_m + narrow_step_margin_m)``, so that the
        orbit's narrow step ``w - |vy| T`` stays ``narrow_step_margin_m`` outside the leg-crossing
        limit. With the constant 0.22 m the narrow step of (0, +-0.3) m/s is 0.10 m, on the limit:
        the law's corrections there are clamped, and the lateral walk loses its mirror symmetry
        (docs/cassie.md, issue 9 (f)). Unchanged for |vy| <= 0.2 m/s (0.04 m: the narrow step of the
        seed's gait 2, (0, 0.2) m/s)."""
        gp = self.gp
        w0 = gp.coronal_step_width_m
        if gp.coronal_width_rule == "constant":
            return w0
        stride = self.params.t_ssp + self.params.t_dsp
        return max(w0, abs(vy_m_s) * stride + gp.min_step_width_m + gp.narrow_step_margin_m)

    def coronal_offset_m(self, stance: Stance) -> float:
        """Virtual stance point minus the stance foot centre in y [m] (0 for cP2): the offset
        ``cp1_virtual_offset_m``, widened with the nominal width (half its widening,
        :meth:`nominal_width_m`)."""
        if self.coronal_kind != "p1":
            return 0.0
        sgn = 1.0 if stance is Stance.LEFT else -1.0
        return -sgn * (self.gp.cp1_virtual_offset_m + 0.5 * self._widen)

    def coronal_state(self, com_y_rel_stance_m: float, stance: Stance) -> float:
        """Coronal H-LIP position (COM minus the (virtual) stance point) [m]."""
        if self.gp.cp1_mode == "offset-step":
            return com_y_rel_stance_m
        return com_y_rel_stance_m - self.coronal_offset_m(stance)

    def desired_step_rates(
        self,
        x_m: float,
        vx_m_s: float,
        y_m: float,
        vy_m_s: float,
        t_in_ssp_s: float,
        stance: Stance,
        steps: tuple[float, float] | None = None,
    ) -> tuple[float, float]:
        """Time derivative (x, y) [m/s] of :meth:`desired_steps` along the H-LIP flow (seed Eq. 3).

        Before the nominal end of SSP the law is evaluated on the closed-form pre-impact prediction,
        which is constant along the LIP flow it predicts with: rate 0 (``step_rate_model="pivot"``
        with ``cp1_pivot="virtual"``: the drift of the virtual-point prediction along the flow about
        the real foot, ``Kv Phi(T - t) (0, lambda^2 o)``). Past it (a late touchdown) the law is
        evaluated on the current state, ``u = u*_s + Kv (X - X*_s)``, whose derivative along the flow
        ``Xdot = (v, lambda^2 p)`` is ``Kv (v, lambda^2 p)`` per plane, p about the pivot the COM falls
        about in the law's model: x about the ankle; y about the foot centre (cP2, and cP1 with
        ``cp1_pivot="foot"``) or the virtual stance point (``cp1_pivot="virtual"``).
        ``steps``: the value of :meth:`desired_steps` at the same state; a plane whose step sits on
        the leg-crossing limit gets rate 0.
        """
        lam2 = self.params.lam**2
        rx = 0.0
        if t_in_ssp_s >= self.expected_ssp_s(stance, 0):
            rx = float(self._kv[0] @ (vx_m_s, lam2 * x_m))
        t_end = self.expected_ssp_s(stance, 1)
        if t_in_ssp_s < t_end:
            if self.gp.step_rate_model != "pivot" or self.foot_pivot:
                return rx, 0.0
            # the law's prediction assumes the COM falls about the (virtual) stance point; it falls
            # about the real foot, so the prediction drifts at Phi(T - t) (0, lam^2 (p - p_virtual))
            a = lam2 * (y_m - self.coronal_state(y_m, stance))
            tau = t_end - t_in_ssp_s
            lam = self.params.lam
            ry = float(self._kv[1] @ (math.sinh(lam * tau) / lam * a, math.cosh(lam * tau) * a))
            return rx, self._unless_on_width_limit(ry, steps)
        yl = y_m if self.foot_pivot else self.coronal_state(y_m, stance)
        ry = float(self._kv[1] @ (vy_m_s, lam2 * yl))
        return rx, self._unless_on_width_limit(ry, steps)

    def _unless_on_width_limit(self, ry: float, steps: tuple[float, float] | None) -> float:
        """``ry``, or 0 when the step width of ``steps`` sits on the leg-crossing limit."""
        if steps is not None and abs(abs(steps[1]) - self.gp.min_step_width_m) < 1e-12:
            return 0.0
        return ry

    def desired_steps(
        self,
        x_m: float,
        vx_m_s: float,
        y_m: float,
        vy_m_s: float,
        t_in_ssp_s: float,
        stance: Stance,
    ) -> tuple[float, float]:
        """Desired (step length x, step width y) [m], swing foot minus stance foot, from the COM state
        relative to the stance foot centre (x, y [m]; vx, vy [m/s]) at ``t_in_ssp_s``."""
        xp, vxp = self._predict(x_m, vx_m_s, t_in_ssp_s, stance, 0)
        lx = float(self.sagittal.step_length(xp, vxp, stance))
        if self.foot_pivot or (self.coronal_kind == "p1" and self.gp.cp1_predict_about_foot):
            # predict the pre-impact state with the real pivot (the foot), then apply the P1 law to
            # it expressed about the virtual stance point
            yp, vp = self._predict(y_m, vy_m_s, t_in_ssp_s, stance, 1)
            yv_pre = self.coronal_state(float(yp), stance)
            ly_virtual = float(self.coronal.step_length(yv_pre, float(vp), stance))
        else:
            yvp, vyp = self._predict(self.coronal_state(y_m, stance), vy_m_s, t_in_ssp_s, stance, 1)
            ly_virtual = float(self.coronal.step_length(yvp, vyp, stance))
        corr = self.correction(stance)
        lx += float(corr[0])
        ly_virtual += float(corr[1])
        # foot-to-foot = virtual-to-virtual + offset(stance) - offset(next stance)
        ly = ly_virtual + self.coronal_offset_m(stance) - self.coronal_offset_m(stance.other)
        # kinematic safety: the swing foot never lands closer than min_step_width_m to the stance
        # foot's side (legs must not cross); inactive on the converged orbits, it acts in transients
        w = self.gp.min_step_width_m
        ly = min(ly, -w) if stance is Stance.LEFT else max(ly, w)
        return lx, ly

    # ------------------------------------------------------------ compiled fast path
    def _refresh_law_table(self) -> None:
        """Rebuild :attr:`law_table` (layout: :mod:`hlip.planner.step_law`) from the current laws,
        horizons, corrections and offsets; called by every method that changes one of them. A law
        the kernel does not know (a plane controller other than :class:`P1Stepping` /
        :class:`P2Stepping`, or a subclass overriding :meth:`desired_steps`) turns the compiled
        path off: :meth:`desired_steps_into` then calls :meth:`desired_steps`."""
        self._refresh_rate_onset()
        laws = (self.sagittal, self.coronal)
        self._compiled = type(self).desired_steps is StepPlanner.desired_steps and all(
            type(c) in (P1Stepping, P2Stepping) for c in laws
        )
        if not self._compiled:
            return
        gp = self.gp
        head = self._law_head
        if head is None or head[0] is not laws[0] or head[1] is not laws[1]:
            # what follows the laws alone (their kinds, gains, orbits), kept until they change
            prm = self.params
            about_foot = self.foot_pivot or (self.coronal_kind == "p1" and gp.cp1_predict_about_foot)
            par0 = [prm.lam, prm.t_dsp, gp.min_step_width_m, 1.0 if about_foot else 0.0]
            for c in laws:
                if isinstance(c, P1Stepping):
                    par0 += (1.0, prm.sigma1, 0.0, c.gain, 0.0)
                elif isinstance(c, P2Stepping):
                    par0 += (2.0, prm.sigma2, c.orbit.d2, c.gain, 0.0)
            v_pre = [
                [
                    float(c.orbit.states.v_pre if isinstance(c, P1Stepping) else c.orbit.stance(st).v_pre)
                    for c in laws
                ]
                for st in (Stance.LEFT, Stance.RIGHT)
            ]
            head = self._law_head = (laws[0], laws[1], par0, v_pre)
        par = list(head[2])  # (one write below)
        for i, st in enumerate((Stance.LEFT, Stance.RIGHT)):
            vx_pre, vy_pre = head[3][i]
            corr = self._corr[st]
            off, off_other = self.coronal_offset_m(st), self.coronal_offset_m(st.other)
            cso = 0.0 if gp.cp1_mode == "offset-step" else off
            t_x, t_y = self.expected_ssp_s(st, 0), self.expected_ssp_s(st, 1)
            par += (t_x, t_y, vx_pre, vy_pre, float(corr[0]), float(corr[1]), off, off_other, cso)
        self.law_table[:] = par

    def _refresh_rate_onset(self) -> None:
        """:attr:`rate_onset_s` per stance: :meth:`desired_step_rates` is (0, 0) while the time in
        SSP is below both planes' :meth:`expected_ssp_s` unless ``step_rate_model="pivot"`` with the
        virtual pivot (its coronal drift before the horizon), whose onset is then -inf; -inf too for
        a subclass that overrides the rate or the horizon (its rate is always evaluated)."""
        cls = type(self)
        own = cls.desired_step_rates is StepPlanner.desired_step_rates and (
            cls.expected_ssp_s is StepPlanner.expected_ssp_s
        )
        zero_early = own and (self.gp.step_rate_model != "pivot" or self.foot_pivot)
        self.rate_onset_s = {
            st: min(self.expected_ssp_s(st, 0), self.expected_ssp_s(st, 1)) if zero_early else -math.inf
            for st in Stance
        }

    @property
    def law_compiled(self) -> bool:
        """Whether :attr:`law_table` holds the laws (:func:`hlip.planner.step_law.step_law` is
        :meth:`desired_steps`); False: a law the kernel does not know (:meth:`_refresh_law_table`)."""
        return self._compiled

    def desired_steps_into(
        self,
        out: np.ndarray,
        x_m: float,
        vx_m_s: float,
        y_m: float,
        vy_m_s: float,
        t_in_ssp_s: float,
        stance: Stance,
    ) -> None:
        """:meth:`desired_steps` written into ``out[0:2]`` (float64) by the compiled kernel
        :func:`hlip.planner.step_law.step_law`: the same operations in the same order, so the same
        floats (tests/test_step_law_kernel.py); the controller's per-tick path. A change of the law
        in :meth:`desired_steps` needs the same change in the kernel (the test then agrees again);
        a law the kernel does not know runs :meth:`desired_steps` (see :meth:`_refresh_law_table`)."""
        if not self._compiled:
            out[0:2] = self.desired_steps(x_m, vx_m_s, y_m, vy_m_s, t_in_ssp_s, stance)
            return
        step_law(self.law_table, x_m, vx_m_s, y_m, vy_m_s, t_in_ssp_s, 0 if stance is Stance.LEFT else 1, out)
