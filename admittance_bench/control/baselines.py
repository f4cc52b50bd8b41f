"""Model-based inner-loop baselines: PD + gravity, and computed torque (exact inverse dynamics).

Both read the true model (a copy of the simulation's MjModel, with an MjData of their own, never
the simulation's) and act on the n active joints named in ``joints``; every other joint is
assumed at rest at ``hold`` (qpos0 by default). ``tau_e`` is the interaction torque acting on the
robot (J^T f_e); every law subtracts it, as (62) does.
"""

from __future__ import annotations

import copy
from collections.abc import Sequence
from typing import Any

import mujoco
import numpy as np

from admittance_bench.control.interfaces import InnerTelemetry
from admittance_bench.control.ranges import arguments
from admittance_bench.control.rbfnn import PAPER_KP, PAPER_KV, positive_vector, tracking_errors
from admittance_bench.errors import invalid
from admittance_bench.kinematics.joints import hold_configuration, select_joints


class RigidBodyModel:
    """Rigid-body terms of the active joints from MuJoCo's RNE, batched by looping over runs.

    Constraints (contacts, limits, equalities) are disabled in the copy: these are the
    free-space dynamics M q̈ + C q̇ + G = τ (+ MuJoCo's passive forces, see ``inverse_dynamics``).
    """

    def __init__(
        self, model: mujoco.MjModel, joints: Sequence[str], discrete: bool = False
    ) -> None:
        """``discrete``: ``inverse_dynamics`` reads q̈ as (v_{k+1} − v_k)/h of the model's
        one-step integrator (MuJoCo's invdiscrete flag; no effect with RK4)."""
        self.model = copy.deepcopy(model)
        self.model.opt.disableflags |= int(mujoco.mjtDisableBit.mjDSBL_CONSTRAINT)
        invdiscrete = int(mujoco.mjtEnableBit.mjENBL_INVDISCRETE)
        if discrete:
            self.model.opt.enableflags |= invdiscrete
        else:
            self.model.opt.enableflags &= ~invdiscrete
        self.joints = select_joints(self.model, joints)
        self.data = mujoco.MjData(self.model)
        self.hold = np.tile(self.model.qpos0, (1, 1))  # (B, nq)
        self._rne = np.zeros(self.model.nv)

    def set_hold(self, hold: np.ndarray | None, n_runs: int) -> None:
        """Configuration of the other joints, (nq,) or (B, nq); qpos0 when None."""
        self.hold = hold_configuration(self.model, hold, n_runs)

    def _load(self, b: int, q: np.ndarray) -> None:
        data = self.data
        data.qpos[:] = self.hold[b % self.hold.shape[0]]
        data.qpos[self.joints.qpos_adr] = q
        mujoco.mj_kinematics(self.model, data)
        mujoco.mj_comPos(self.model, data)

    def _rne_at(self, v: np.ndarray | None, acc: np.ndarray | None) -> np.ndarray:
        """RNE at the loaded q: M acc + C(q, v) v + G over the active dofs (v, acc (n,) or 0)."""
        data, dofs = self.data, self.joints.dof_adr
        data.qvel[:] = 0.0
        if v is not None:
            data.qvel[dofs] = v
        mujoco.mj_comVel(self.model, data)
        data.qacc[:] = 0.0
        if acc is not None:
            data.qacc[dofs] = acc
        mujoco.mj_rne(self.model, data, int(acc is not None), self._rne)
        return self._rne[dofs].copy()

    def gravity(self, q: np.ndarray) -> np.ndarray:
        """G(q) [N m] (B, n): qfrc_bias at zero velocity."""
        out = np.empty_like(q, dtype=float)
        for b in range(q.shape[0]):
            self._load(b, q[b])
            out[b] = self._rne_at(None, None)
        return out

    def inverse_dynamics(self, q: np.ndarray, dq: np.ndarray, ddq: np.ndarray) -> np.ndarray:
        """mj_inverse over the active joints [N m] (B, n): M q̈ + C q̇ + G − passive (damping,
        springs), so that forward dynamics with these torques gives q̈ exactly (with
        ``discrete``: the one-step integrator's velocity change over one physics step h is h q̈)."""
        out = np.empty_like(q, dtype=float)
        data, dofs = self.data, self.joints.dof_adr
        for b in range(q.shape[0]):
            data.qpos[:] = self.hold[b % self.hold.shape[0]]
            data.qpos[self.joints.qpos_adr] = q[b]
            data.qvel[:] = 0.0
            data.qvel[dofs] = dq[b]
            data.qacc[:] = 0.0
            data.qacc[dofs] = ddq[b]
            mujoco.mj_inverse(self.model, data)
            out[b] = data.qfrc_inverse[dofs]
        return out


def _per_joint(value: Sequence[float] | float, n: int) -> np.ndarray:
    arr = np.asarray(value, dtype=float)
    return np.full(n, float(arr)) if arr.ndim == 0 else arr


class _ModelBased:
    """Shared set-up of the model-based baselines."""

    kp: np.ndarray  # (n,) set by each law

    def __init__(
        self, model: mujoco.MjModel, joints: Sequence[str], discrete: bool = False
    ) -> None:
        self.dynamics = RigidBodyModel(model, joints, discrete)
        self.n = self.dynamics.joints.n
        self.n_runs = 1

    def reset(
        self, n_runs: int, seed: int | np.random.SeedSequence = 0, hold: np.ndarray | None = None
    ) -> None:
        """Start B = n_runs runs (no state; ``seed`` unused); ``hold``: qpos of other joints."""
        if int(n_runs) != n_runs or n_runs < 1:
            raise invalid("n_runs", n_runs, "an integer >= 1")
        self.n_runs = int(n_runs)
        self.dynamics.set_hold(hold, self.n_runs)

    def _check(self, q: np.ndarray, dt: float) -> None:
        if not dt > 0:
            raise invalid("dt", dt, "a control period > 0 [s]")
        if np.shape(q) != (self.n_runs, self.n):
            raise invalid("q.shape", np.shape(q), f"({self.n_runs}, {self.n})")

    def diagnostics(self) -> dict[str, Any]:
        return {}

    def telemetry(self) -> InnerTelemetry:
        """K_p only: a model-based law has no estimate, weights or nodes."""
        return InnerTelemetry(self.kp)


class PdGravityController(_ModelBased):
    """PD with gravity compensation from the true model, in the inner law's error terms:

    τ = G(q) + K_v e_v − τ_e,  e_v = ė_p + K_p e_p   (the PD stiffness is K_v K_p, damping K_v),

    i.e. (62) with F̂ replaced by the true gravity; same gains as the networks (paper defaults).
    """

    kv: np.ndarray
    gravity_compensation: bool

    def __init__(
        self,
        model: mujoco.MjModel,
        joints: Sequence[str],
        kp: Sequence[float] = PAPER_KP,
        kv: Sequence[float] = PAPER_KV,
        gravity_compensation: bool = True,
    ) -> None:
        """kp (n,) [1/s], kv (n,) [N m s/rad]."""
        params = {k: v for k, v in locals().items() if k not in ("self", "__class__")}
        settings = self.check_parameters(**params)
        super().__init__(model, joints)
        vars(self).update(settings)

    @classmethod
    def check_parameters(cls, **params: Any) -> dict[str, Any]:
        """The constructor's settings (``kp``, ``kv``, ``gravity_compensation``), or the
        ``ConfigError`` of the first bad parameter; the check before a run calls it without
        building the controller (the joints are looked up in ``model``, no copy of it is made)."""
        p = arguments(cls, params)
        n = select_joints(p["model"], p["joints"]).n
        return {
            "kp": positive_vector("inner.kp", p["kp"], n),
            "kv": positive_vector("inner.kv", p["kv"], n),
            "gravity_compensation": bool(p["gravity_compensation"]),
        }

    def torque(
        self,
        q: np.ndarray,
        dq: np.ndarray,
        q_r: np.ndarray,
        dq_r: np.ndarray,
        ddq_r: np.ndarray,
        tau_e: np.ndarray,
        dt: float,
    ) -> np.ndarray:
        """τ [N m] (B, n)."""
        self._check(q, dt)
        e_v = tracking_errors(q, dq, q_r, dq_r, ddq_r, self.kp)[4]
        g = self.dynamics.gravity(q) if self.gravity_compensation else 0.0
        return g + self.kv * e_v - tau_e


class ComputedTorqueController(_ModelBased):
    """Exact inverse dynamics (the upper bound no learner can beat):

    τ = mj_inverse(q, q̇, a) − τ_e,  a = q̈_r + K_d ė + K_p e,  e = q_r − q,

    so the tracking error obeys ë + K_d ė + K_p e = 0 (defaults: critically damped at 10 rad/s).
    Its gains are its own (units 1/s², 1/s), not the paper's K_p, K_v. With ``discrete=True``
    (default) the acceleration is imposed on the simulator's discrete step, (v_{k+1} − v_k)/h = a,
    exact when the torque is recomputed at every physics step h (MuJoCo's invdiscrete: it undoes
    the M → M − h ∂f/∂v of implicit damping); ``discrete=False`` imposes the continuous q̈ = a.
    """

    kd: np.ndarray

    def __init__(
        self,
        model: mujoco.MjModel,
        joints: Sequence[str],
        kp: Sequence[float] | float = 100.0,
        kd: Sequence[float] | float = 20.0,
        discrete: bool = True,
    ) -> None:
        """kp [1/s²], kd [1/s]: scalars or (n,)."""
        params = {k: v for k, v in locals().items() if k not in ("self", "__class__")}
        settings = self.check_parameters(**params)
        super().__init__(model, joints, discrete)
        vars(self).update(settings)

    @classmethod
    def check_parameters(cls, **params: Any) -> dict[str, Any]:
        """The constructor's gains (``kp``, ``kd``), or the ``ConfigError`` of the first bad
        parameter; the check before a run calls it without building the controller (the joints
        are looked up in ``model``, no copy of it is made)."""
        p = arguments(cls, params)
        n = select_joints(p["model"], p["joints"]).n
        return {
            "kp": positive_vector("inner.kp", _per_joint(p["kp"], n), n),
            "kd": positive_vector("inner.kd", _per_joint(p["kd"], n), n),
        }

    def torque(
        self,
        q: np.ndarray,
        dq: np.ndarray,
        q_r: np.ndarray,
        dq_r: np.ndarray,
        ddq_r: np.ndarray,
        tau_e: np.ndarray,
        dt: float,
    ) -> np.ndarray:
        """τ [N m] (B, n)."""
        self._check(q, dt)
        acc = ddq_r + self.kd * (dq_r - dq) + self.kp * (q_r - q)
        return self.dynamics.inverse_dynamics(q, dq, acc) - tau_e
