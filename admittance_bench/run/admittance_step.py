"""The outer admittance loop of a contact task: one sample over B rows (full_stack, tasks)."""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np


class AdmittanceStep:
    """The outer loop's state over B rows: the last transition's start, the modified reference.

    ``part`` is the task's config block (full_stack's keys), ``outers`` the controllers with the
    rows they serve (``run.rows.Rows``), ``x_home`` (B,) [m] the penetration at the pose
    held when the loop starts (x_r's start), ``period`` [s], ``scale`` [N per normalized unit].

    At sample k the outer controllers read chi_k = [x_k; x_d,k] and the measured force f_k in scaled
    units (chi / ell, f / (force_scale ell), ell = ``length_scale_m``), learn from
    (chi_{k−1}, f_{k−1}) → chi_k on the rows of their mask (contact at both samples when
    ``learn_in_contact_only``, not across a restart of x_d, live rows), and give f* = iota chi
    (+ exploration), bounded to ``force_limit_N``. The modified reference x_r follows from f*
    (``reference``: ``integral`` x_r += k_f (f_e − f*), or ``solve`` f_e = iota_x x_r + iota_d x_d
    for x_r, low-passed by ``reference_lowpass_s``), kept within [min(x_r(0), min_depth_m),
    max_depth_m] and rate limited (``rate_limit_m_s``).

    Where the exploration enters (``exploration``, full_stack only; the others: ``force``):
    ``force``
    as above (e_k = act − iota chi is in f*); ``reference``: f* = iota chi and the returned x_r is
    moved by ``exploration_reference_m`` e_k (within the same bounds; the admittance's own state
    x_r carries no exploration); ``torque``: f* = iota chi, and ``push_N`` =
    ``exploration_torque_N``
    e_k [N] is the force along u the task's joint torques add at the hand. From ``greedy_after_s``
    (> 0) on, e_k = 0 in every mode: the loop applies the greedy f* = iota chi.

    The transition a learner sees (``transitions``, full_stack only): ``sampled`` as above;
    ``averaged``: the task passes the period's mean penetration x̄ and measured force f̄ (``mean``),
    and the transition is (x̄_{k−1}, f̄_{k−1}) → x̄_{k−1} + x_k − x_{k−1}. A contact
    C ẋ + K x = −f with K, C held over the period gives x_k − x_{k−1} = −(T/C) (K x̄ + f̄):
    model (4) holds for it exactly, where between the samples themselves it holds only to first
    order in T. It is learned from only when the hand touched at every physics step of the period.
    """

    def __init__(
        self, part: Any, outers: Sequence[Any], x_home: np.ndarray, period: float, scale: float
    ):
        n = x_home.size
        self.part, self.outers, self.n = part, outers, n
        self.scale, self.ell = float(scale), float(part.length_scale_m)
        self.x_r = x_home.copy()
        self.x_lo = np.minimum(x_home, float(part.min_depth_m))  # x_r may retract behind
        rate = float(part.rate_limit_m_s)
        self.step_max = rate * period if rate > 0 else np.inf
        self.lowpass = period / (period + float(part.reference_lowpass_s))
        self.chi_prev: np.ndarray | None = None
        self.f_prev: np.ndarray | None = None
        self.touched = np.zeros(n, dtype=bool)
        self.iota = np.zeros((n, 1, 2))  # the sample's admittance gain per row
        self.f_star = np.zeros(n)
        self.f_clip = np.zeros(n)  # f* bounded [normalized units]
        self.mode = str(part.get("exploration", "force"))
        self.gain_m = float(part.get("exploration_reference_m", 0.0))
        self.gain_N = float(part.get("exploration_torque_N", 0.0))
        self.push_N = np.zeros(n)  # the hand's exploration push along u [N] (torque)
        after = float(part.get("greedy_after_s", 0.0))
        self.greedy_from = int(round(after / period)) if after > 0.0 else None  # sample
        # the config's values, read once here (a DictConfig lookup costs microseconds)
        self.contact_only = bool(part.learn_in_contact_only)
        self.force_limit_N = part.force_limit_N
        self.reference = str(part.reference)
        self.iota_x_min, self.integral_gain = part.iota_x_min, part.integral_gain
        self.max_depth_m = part.max_depth_m

    def __call__(
        self, k: int, x: np.ndarray, x_d: float | np.ndarray, f_meas: np.ndarray,
        alive: np.ndarray, restarted: bool,
        mean: tuple[np.ndarray, np.ndarray, np.ndarray] | None = None,
    ) -> np.ndarray:  # fmt: skip
        """Sample k: penetration x [m] (B,), desired x_d [m] (scalar or (B,)), measured force
        along u [N] (B,), live rows (B,) bool, whether x_d jumped at k; ``mean``: over the
        period that ended at k, the mean penetration [m], mean measured force [N] and whether
        the hand touched throughout (each (B,)), for ``transitions=averaged``; returns the new
        x_r [m] (B,)."""
        ell, n = self.ell, self.n
        f_norm = f_meas / self.scale
        chi = np.stack([x, np.full(n, x_d)], axis=1)
        chi = np.where(alive[:, None], chi, 0.0)  # dead rows: harmless zeros
        f_now = np.where(alive, f_norm, 0.0)[:, None]
        touching = f_meas < 0.0
        in_model = (touching & self.touched) | (not self.contact_only)
        prev = self.chi_prev
        start, force, end = prev, self.f_prev, chi  # the transition learned from
        if mean is not None and prev is not None:
            x_mean, f_mean, held = mean
            start = np.stack([np.where(alive, x_mean, 0.0), prev[:, 1]], axis=1)
            force = np.where(alive, f_mean / self.scale, 0.0)[:, None]
            end = np.stack([start[:, 0] + chi[:, 0] - prev[:, 0], chi[:, 1]], axis=1)
            in_model = in_model & (held | (not self.contact_only))
        learn = in_model & alive & (self.chi_prev is not None) & (not restarted)
        for g in self.outers:
            t = g.take
            if start is not None and force is not None:
                g.ctrl.update(t(start) / ell, t(force) / ell, t(end) / ell, k - 1, t(learn))
            self.iota[g.rows] = g.ctrl.admittance_gain(k)
            self.f_star[g.rows] = ell * g.ctrl.act(t(chi) / ell, k)[:, 0]  # (58) + e
        lim = self.force_limit_N / self.scale
        e = np.zeros(n)  # the exploration e_k [normalized force units]
        greedy_now = self.greedy_from is not None and k >= self.greedy_from
        if self.mode != "force" or greedy_now:  # f* greedy; e enters x_r or the torques
            greedy = ell * np.einsum("bn,bn->b", self.iota[:, 0, :], chi / ell)
            e = np.zeros(n) if greedy_now else (self.f_star - greedy) / ell
            self.f_star = greedy
            self.push_N = self.gain_N * e if self.mode == "torque" else self.push_N
        self.f_clip = f_clip = np.clip(self.f_star, -lim, lim)
        x_r = self.x_r
        if self.reference == "solve":
            i_x = self.iota[:, 0, 0]
            ok = np.abs(i_x) > self.iota_x_min
            target = np.where(ok, x + (f_norm - f_clip) / np.where(ok, i_x, 1.0), x_d)
            target = x_r + self.lowpass * (target - x_r)
        else:
            target = x_r + self.integral_gain * (f_norm - f_clip)
        step = np.clip(target - x_r, -self.step_max, self.step_max)
        self.x_r = np.clip(x_r + step, self.x_lo, self.max_depth_m)
        self.chi_prev, self.f_prev, self.touched = chi, f_now, touching
        if self.mode == "reference":
            return np.clip(self.x_r + self.gain_m * e, self.x_lo, self.max_depth_m)
        return self.x_r
