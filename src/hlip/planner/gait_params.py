"""Gait constants of the planner and of the swing / leg-length trajectories (SI units).

Durations T_SSP, T_DSP and the H-LIP height z0 (seed Sec. II), the leg-length and swing-foot
trajectory shape (seed Sec. IV-C, Eq. 21's smoothing), the orbit choices per plane and the stepping
gain scale (seed Eq. 15: K = gain_scale K*), and the step-to-step model-error compensation.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

from hlip.params import HLIPParams

__all__ = ["GaitParams"]


@dataclass(frozen=True)
class GaitParams:
    """Gait constants (SI units). Defaults: T_SSP 0.35 s, T_DSP 0.05 s (peer values)."""

    t_ssp_s: float = 0.35
    t_dsp_s: float = 0.05
    leg_length_m: float = 0.84  # nominal leg length L0 (hip-pitch joint to foot centre)
    # H-LIP height (the COM sits at 0.820-0.827 m while walking; z0 = 0.82 helps the compensation-off
    # seed gaits but makes the -0.6 m/s envelope commands miss: kept at 0.8, docs/cassie.md (d))
    z0_m: float = 0.8
    swing_retraction_m: float = 0.13
    push_off_m: float = 0.0
    touchdown_extension_m: float = 0.04
    late_extension_m_s: float = 0.4
    blend_fraction: float = 0.85
    coronal_step_width_m: float = 0.22  # cP2 nominal step width w (l_L = v T - w, l_R = v T + w)
    sagittal_p2_asymmetry_m: float = 0.05  # sP2 "step width" (l_L = v T - a, l_R = v T + a)
    cp1_virtual_offset_m: float = 0.11
    swing_target: Literal["foot-height", "profile"] = "foot-height"  # see swing_height_target
    swing_apex_m: float = 0.12
    # feed-forward of the swing-leg length that tracks the foot height (trajectories.
    # swing_length_target): "height" (default: only the height target's acceleration) or "full" (the
    # exact second derivative, with the curvature and the foot's planned horizontal acceleration
    # relative to the hip: the touchdowns come near T_SSP on both stances at speed and the envelope's
    # lateral misses mostly go, but gait 3 with the compensation off / --qp clf misses and the
    # uneven-ground walk of seed 0 falls; not yet the default, docs/cassie.md, issue 9 (f))
    swing_length_ff: Literal["height", "full"] = "height"
    # swing foot height target at the end of SSP [m]: 1 cm below the floor, so that a foot up to
    # 8 mm above its target still lands by T_SSP instead of hovering on the late descent while the
    # law's target runs on the current state (0 before: the SSPs of 0.375 s at 1.0 m/s, the vy
    # drift; docs/cassie.md, *Speed*)
    swing_touchdown_height_m: float = -0.01
    late_descent_m_s: float = 0.3
    min_step_width_m: float = 0.1
    # the coronal orbit's nominal width per lateral command (StepPlanner.nominal_width_m): "margin"
    # (default: widened, when |vy| (T_SSP + T_DSP) needs it, so that the orbit's narrow step stays
    # narrow_step_margin_m outside the leg-crossing limit min_step_width_m: 0.22 m up to |vy| = 0.225
    # m/s, 0.23 m for gait 3's 0.25, 0.25 m at 0.3) or "constant" (coronal_step_width_m,
    # cp1_virtual_offset_m: the narrow step of (0, +-0.3) on the limit). 0.03 m by measurement: the
    # envelope 42 / 2 / 0 and the seed gaits within; 0.04 cost gait 3 its compensation-off last 2 s
    # (docs/cassie.md, issue 9 (f), (g))
    coronal_width_rule: Literal["constant", "margin"] = "margin"
    narrow_step_margin_m: float = 0.03
    # "offset-step": the state about the real foot, the offset on the step only
    cp1_mode: Literal["virtual-point", "offset-step"] = "virtual-point"
    cp1_predict_about_foot: bool = False  # True: predict about the real foot (tried: falls)
    # cP1 pivot model: "virtual" (the law's H-LIP pivots about the virtual stance point) or "foot"
    # (the COM pivots about the real foot: the prediction is about the foot and the known pivot bias
    # moves the law's fixed point, StepPlanner.pivot_bias; docs/cassie.md, issue 9's diagnosis)
    cp1_pivot: Literal["virtual", "foot"] = "foot"
    coronal_gain_scale: float = 1.0  # extra factor on the coronal gain
    gain_scale: float = 1.0  # stepping gain K = gain_scale * K* (K* deadbeat, seed Eq. 15)
    # step-to-step model-error compensation (StepPlanner.record_touchdown): "off", "w" (dynamics
    # residual w per stance) or "w+step" (w and the swing-foot placement error d per stance)
    model_error: Literal["off", "w", "w+step"] = "w+step"
    model_error_window: int = 3  # residuals averaged per stance (the last N steps of each stance)
    # over the window (the median ignores one push)
    model_error_average: Literal["median", "mean"] = "median"
    # rate of the planned step fed forward before T_SSP (StepPlanner.desired_step_rates): "hlip" (the
    # law's own model: 0) or "pivot" (cp1_pivot="virtual" only: the drift of the virtual-point
    # prediction along the flow about the real foot; a diagnosis variant: gait 2 falls, docs) or
    # "previous" (default; the Cassie controller: the rate the law's target drifted at over the last 0.15 s of
    # the previous SSP of the same stance, CassieController._late_drift_sample; the step rows' PD
    # lagged that drift by ~1 cm at 1.0 m/s: docs/cassie.md, *Speed*)
    step_rate_model: Literal["hlip", "pivot", "previous"] = "previous"
    # step_rate_model="previous": the late-SSP window the drift is measured over (its last
    # late_drift_window_s before T_SSP) [s], the shortest sampled span within it that counts [s], and
    # the SSPs of the same stance whose median is fed forward (an odd one does not count)
    late_drift_window_s: float = 0.15
    late_drift_min_span_s: float = 0.05
    late_drift_history: int = 3
    # the horizon the step law predicts the pre-impact state to (StepPlanner.expected_ssp_s):
    # "nominal" (T_SSP), "realised" (per stance, min(T_SSP, median of the last touchdown_window
    # realised SSP durations of that stance), with the compensation's residual on the horizon's map,
    # model_error_map: reaches the forward diagonals, but gait 3 overshoots with --qp clf and with the
    # estimator, issue 9 (e)), "auto" (realised with model_error="off", nominal with the compensation,
    # issue 9 (d)) or "sagittal" (realised in the sagittal plane, as "auto" in the coronal one: the
    # forward speed at 0.3-1.0 m/s, docs/cassie.md *Speed*). Default "realised" (with
    # touchdown_window = 5): the envelope 38 / 6 / 0 against "auto"'s 30 / 14 / 0, the seed gaits the
    # same on both windows; it loses sP2 (1.0, 0) (vy +0.07 / +0.10, no fall; docs/cassie.md, *The
    # horizon's window*). Without the compensation "realised" and "auto" are the same horizon.
    touchdown_time: Literal["nominal", "realised", "auto", "sagittal"] = "realised"
    # SSPs of the same stance in the realised horizon's median: with the compensation (model_error
    # "w" / "w+step") touchdown_window, with model_error="off" touchdown_window_off. With the
    # compensation the fixed-point solve is on the horizon's step-to-step maps
    # (model_error_map="horizon"), and a 3-SSP horizon that follows the SSP spread at 1.0 m/s moves
    # the correction at every touchdown ("realised": sP2 (1.0, 0) falls; with 5 it walks); without
    # it the law alone follows the spread harmlessly and 3 follows a command change one stride sooner
    # (gaits 2, 3 with the compensation off); docs/cassie.md, *Envelope*, *The horizon's window*
    touchdown_window: int = 5
    touchdown_window_off: int = 3
    # the step-to-step map the compensation's residual w refers to (StepPlanner._map): "nominal"
    # (T_SSP) or "horizon" (each stance's SSP lasting the law's horizon, expected_ssp_s; the same
    # as "nominal" with touchdown_time="nominal"; docs/cassie.md, issue 9 (e))
    model_error_map: Literal["nominal", "horizon"] = "horizon"
    # the state the compensation's residual and fixed point refer to (StepPlanner.record_touchdown):
    # "pre-impact" (the measured state at touchdown, the earlier rule) or "law-input" (the state the
    # step law acts on at touchdown: the pre-impact state predicted to the law's horizon, seed Eq. 3;
    # the same when the touchdown is at or past the horizon; docs/cassie.md, issue 9 (f))
    model_error_state: Literal["pre-impact", "law-input"] = "pre-impact"
    # what the stance (SSP) and both DSP leg-length targets hold (the Cassie controller's target
    # kernels, kernels.level_hip): "length" (the profile's hip-to-foot length, whatever the leg's
    # angle: the hip drops by L - sqrt(L^2 - dx^2) when the hip is dx ahead of or behind the foot, 5 cm
    # at 1 m/s) or "height" (the profile's length when the hip is over the ankle, L_d = sqrt(L_p^2 +
    # dx^2 - c^2) with dx the sagittal hip-minus-foot-centre offset and c the ankle's: the hip height,
    # hence z0, of the H-LIP (seed Sec. II) at every speed; docs/cassie.md, *Speed*)
    leg_target: Literal["length", "height"] = "height"
    # the swing-leg length target's second derivative (CassieController._swing_length_from_height):
    # "vertical" (the height profile's term only) or "qp" (the whole second derivative, with the
    # previous tick's QP accelerations: the touchdowns on time at 0.3-0.6 m/s, but sP1 falls at
    # 1.0 m/s; docs/cassie.md, *Speed*)
    swing_curvature: Literal["vertical", "qp"] = "vertical"
    # the swing height bump's rising half (trajectories.swing_bump): "sin2" (h sin^2(pi t / T_SSP):
    # 2 h (pi / T)^2 = 19 m/s^2 of upward acceleration from the first SSP tick) or "smooth" (a quintic
    # with zero acceleration at lift-off, the same apex and the same falling half: the loaded
    # trailing leg is not wound up while its foot is still on the floor; docs/cassie.md, (g))
    swing_liftoff: Literal["sin2", "smooth"] = "sin2"

    def hlip(self) -> HLIPParams:
        """The H-LIP parameters of both planes."""
        return HLIPParams(z0=self.z0_m, t_ssp=self.t_ssp_s, t_dsp=self.t_dsp_s)
