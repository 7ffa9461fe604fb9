"""Contact-aided right-invariant extended Kalman filter on SE_4(3) (Hartley et al., IJRR 2020).

State ``X = (R, v, p, d_left, d_right)``: IMU orientation ``R`` (body to world), IMU velocity ``v``
[m/s] and position ``p`` [m] in the world, and the world position of each foot's contact point ``d_j``
[m] while that foot is in contact (Hartley et al., Sec. 4: augmented on touchdown, marginalised on
lift-off). Biases are not estimated (the simulated IMU has none; see docs/estimation.md).

Process model (Hartley et al. eq. 19, no bias), body-frame IMU readings ``w~`` [rad/s], ``a~`` [m/s^2]::

    dR/dt = R (w~ - n_g)^,   dv/dt = R (a~ - n_a) + g,   dp/dt = v,   dd_j/dt = R n_dj.

Right-invariant error ``eta = X_hat X^-1 = exp(xi)``, ``xi = (xi_R, xi_v, xi_p, xi_dL, xi_dR)`` (15,),
obeys ``dxi/dt = A xi + Ad_X_hat n`` with ``A`` zero except ``A[v, R] = g^`` and ``A[p, v] = I``
(eq. 24). Discretised over one tick ``dt``: ``Phi = I + A dt + A^2 dt^2 / 2`` (exact: ``A^3 = 0``) and
``Q_d = Phi Ad Q_c Ad^T Phi^T dt`` (eq. 25).

Contact measurement (right-invariant observation ``Y = X^-1 b``, eq. 30): the leg kinematics give the
contact point in the IMU frame, ``h_j = R^T (d_j - p) + noise``; the innovation
``z = R_hat h_j + p_hat - d_hat_j`` has ``H = [0, 0, -I, I_j]`` (eq. 31) and noise
``N = R_hat Sigma_h R_hat^T``. Update: ``K = P H^T (H P H^T + N)^-1``, ``X+ = exp(K z) X_hat``,
``P+ = (I - K H) P (I - K H)^T + K N K^T`` (Joseph form).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from hlip.errors import InvalidParameter
from hlip.sim.estimators import inekf_kernels as kern
from hlip.sim.estimators.lie import exp_sek3

__all__ = ["InEKF", "InEKFConfig"]

FloatArray = NDArray[np.float64]
N_FEET = 2
DIM = 9 + 3 * N_FEET  # R, v, p, feet
_R, _V, _P = slice(0, 3), slice(3, 6), slice(6, 9)


def _foot(j: int) -> slice:
    return slice(9 + 3 * j, 12 + 3 * j)


@dataclass(frozen=True)
class InEKFConfig:
    """Noise model of the filter (standard deviations; per-sample ones are converted to densities
    with the IMU sample period).

    Attributes:
        gyro_noise_rad_s: Gyro white noise per sample [rad/s] (model: ``noise="5e-4"``).
        accel_noise_m_s2: Accelerometer white noise per sample [m/s^2] (model: ``noise="1e-2"``).
        contact_velocity_noise_m_s: Random-walk density of a contact point, [m/s / sqrt(Hz)]: the
            foot is not a fixed point (it rolls on the capsule, slips a little).
        kinematics_noise_m: Added isotropic std of the leg-kinematics contact position [m]
            (contact point moving on the capsule, link flexibility), on top of what the caller passes.
        init_orientation_std_rad, init_velocity_std_m_s, init_position_std_m: Initial std.
        gravity_m_s2: World gravity vector [m/s^2].
    """

    gyro_noise_rad_s: float = 5e-4
    accel_noise_m_s2: float = 1e-2
    contact_velocity_noise_m_s: float = 0.05
    kinematics_noise_m: float = 0.005
    init_orientation_std_rad: float = 0.01
    init_velocity_std_m_s: float = 0.05
    init_position_std_m: float = 0.01
    gravity_m_s2: tuple[float, float, float] = (0.0, 0.0, -9.81)

    def __post_init__(self) -> None:
        for name in (
            "gyro_noise_rad_s",
            "accel_noise_m_s2",
            "contact_velocity_noise_m_s",
            "kinematics_noise_m",
            "init_orientation_std_rad",
            "init_velocity_std_m_s",
            "init_position_std_m",
        ):
            v = getattr(self, name)
            if not (math.isfinite(v) and v >= 0):
                raise InvalidParameter(name, v, "a finite number >= 0")


class InEKF:
    """The filter. ``propagate`` once per IMU sample, ``update`` with the contact flags and the leg
    kinematics of the same tick.

    Args:
        config: Noise model.
        rotation, velocity_m_s, position_m: Initial IMU orientation (body to world), velocity [m/s]
            and position [m] in the world.
    """

    def __init__(
        self,
        config: InEKFConfig,
        rotation: FloatArray,
        velocity_m_s: FloatArray,
        position_m: FloatArray,
    ) -> None:
        self.cfg = config
        self.R = np.array(rotation, dtype=float)
        self.v = np.array(velocity_m_s, dtype=float)
        self.p = np.array(position_m, dtype=float)
        self.d = np.zeros((N_FEET, 3))
        self.active = np.zeros(N_FEET, dtype=bool)
        self.P = np.zeros((DIM, DIM))
        self.P[_R, _R] = np.eye(3) * config.init_orientation_std_rad**2
        self.P[_V, _V] = np.eye(3) * config.init_velocity_std_m_s**2
        self.P[_P, _P] = np.eye(3) * config.init_position_std_m**2
        self.g = np.array(config.gravity_m_s2, dtype=float)

    # ------------------------------------------------------------------ propagation
    def propagate(self, gyro_rad_s: FloatArray, accel_m_s2: FloatArray, dt_s: float) -> None:
        """Integrate one IMU sample over ``dt_s`` [s] (mean: eq. 19 with constant body-frame inputs
        over the sample; covariance: eq. 25). Per-sample noise stds become densities ``sigma^2 dt``."""
        cfg = self.cfg
        kern.propagate(
            self.R, self.v, self.p, self.d, self.active, self.P,
            np.asarray(gyro_rad_s, dtype=float), np.asarray(accel_m_s2, dtype=float), dt_s, self.g,
            cfg.gyro_noise_rad_s**2 * dt_s, cfg.accel_noise_m_s2**2 * dt_s, cfg.contact_velocity_noise_m_s**2,
        )  # fmt: skip

    # ------------------------------------------------------------------ contacts
    def update(
        self, contact: NDArray[np.bool_], foot_in_body_m: FloatArray, foot_cov_body: FloatArray
    ) -> None:
        """Contact switching and the leg-kinematics update (Hartley et al. Sec. 4-5).

        Args:
            contact: (2,) whether each foot (left, right) is in contact now.
            foot_in_body_m: (2, 3) contact point of each foot in the IMU frame [m] (leg kinematics).
            foot_cov_body: (2, 3, 3) covariance of ``foot_in_body_m`` [m^2] from the encoders
                (``J Sigma_q J^T``); ``kinematics_noise_m`` is added.
        """
        k2 = self.cfg.kinematics_noise_m**2
        rows: list[int] = []
        for j in range(N_FEET):
            if contact[j] and not self.active[j]:  # the touchdown sample defines d_j
                cov_w = self.R @ (foot_cov_body[j] + np.eye(3) * k2) @ self.R.T
                self._augment(j, foot_in_body_m[j], cov_w)
            elif not contact[j] and self.active[j]:
                self.active[j] = False
                self._clear_inactive()
            elif contact[j]:
                rows.append(j)
        if not rows:
            return
        mask = np.zeros(N_FEET, dtype=bool)
        mask[rows] = True
        kern.update(
            self.R, self.v, self.p, self.d, self.active, self.P, mask,
            np.ascontiguousarray(foot_in_body_m, dtype=float),
            np.ascontiguousarray(foot_cov_body, dtype=float), k2,
        )  # fmt: skip

    def _augment(self, j: int, h_body: FloatArray, cov_w: FloatArray) -> None:
        """New contact: ``d_j = p + R h_j``; right-invariant error ``xi_dj = xi_p + R dh``
        (Hartley et al. eq. 41: ``P <- F P F^T + G Sigma G^T`` with F copying the p rows)."""
        self.d[j] = self.p + self.R @ h_body
        f = _foot(j)
        self.P[f, :] = self.P[_P, :]
        self.P[:, f] = self.P[:, _P]
        self.P[f, f] = self.P[_P, _P] + cov_w
        self.active[j] = True

    def _apply(self, delta: FloatArray) -> None:
        """``X <- exp(delta) X`` (left multiplication: right-invariant update)."""
        dR, vecs = exp_sek3(delta)
        self.R = dR @ self.R
        self.v = dR @ self.v + vecs[0]
        self.p = dR @ self.p + vecs[1]
        for j in range(N_FEET):
            if self.active[j]:
                self.d[j] = dR @ self.d[j] + vecs[2 + j]

    def _clear_inactive(self) -> None:
        for j in range(N_FEET):
            if not self.active[j]:
                f = _foot(j)
                self.P[f, :] = 0.0
                self.P[:, f] = 0.0

    # ------------------------------------------------------------------ outputs
    def error_to(self, rotation: FloatArray, velocity_m_s: FloatArray, position_m: FloatArray) -> FloatArray:
        """Right-invariant error ``log(X_hat X^-1)`` of (R, v, p) against a true state, (9,): the
        quantity whose covariance is ``P[:9, :9]`` (for consistency tests)."""
        from hlip.sim.estimators.lie import left_jacobian_so3, log_so3

        dR = self.R @ rotation.T
        phi = log_so3(dR)
        jinv = np.linalg.inv(left_jacobian_so3(phi))
        return np.concatenate([phi, jinv @ (self.v - dR @ velocity_m_s), jinv @ (self.p - dR @ position_m)])
