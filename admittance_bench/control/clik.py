"""Closed-loop inverse kinematics, paper eq. (60) and Fig. 3.

Maps the modified reference x_r (Cartesian, from the outer loop) to the joint reference
(q_r, q̇_r, q̈_r) of the inner loop:

- ``method="transpose"`` (the paper's eq. (60)):  q̇_r = K_a Jᵀ(q_r) e_c
- ``method="dls"`` (damped least squares):        q̇_r = Jᵀ (J Jᵀ + λ² I)⁻¹ (ẋ_r + K_a e_c)

with e_c = x_r − κ(q_r) the task error of the site (position [m]; optionally also the orientation
error [rad], as a world-frame rotation vector), J the site Jacobian over the active joints.

Integration (explicit Euler at the control rate): at each ``step`` the error and Jacobian are
evaluated at the current q_r,k, then q_r,k+1 = clip(q_r,k + dt q̇_r,k) to the joint ranges. The
returned q̇_r is the rate actually applied, (q_r,k+1 − q_r,k)/dt, so it is zero into a limit, and
q̈_r is its backward difference (zero at the first step after ``reset``). ``step`` returns q_r,k+1.

The kinematics come from MuJoCo (mj_kinematics, mj_comPos, mj_jacSite) on a copy of the model and
one MjData per run, all owned here; the simulation's MjData is never touched. Joints of the model
that are not active are held at the configuration given to ``reset`` (qpos0 by default).
"""

from __future__ import annotations

import copy
from collections.abc import Sequence

import mujoco
import numpy as np

from admittance_bench.control.joints import hold_configuration, select_joints
from admittance_bench.errors import ConfigError

METHODS = ("transpose", "dls")


class Clik:
    """CLIK of one site over the active joints, batched over B independent runs."""

    def __init__(
        self,
        model: mujoco.MjModel,
        joints: Sequence[str],
        site: str = "right_hand",
        gain: float | Sequence[float] = 20.0,
        method: str = "transpose",
        damping: float = 0.05,
        orientation: bool = False,
        orientation_weight: float = 1.0,
        clip_to_limits: bool = True,
        dt: float | None = None,
    ) -> None:
        """``gain`` K_a: scalar or one per task row (3, or 6 with ``orientation``); for "transpose"
        [rad²/(m² s)], for "dls" [1/s]. ``damping`` λ of "dls" [m]. ``orientation_weight`` [m/rad]
        scales the orientation rows of the error and Jacobian. ``dt`` [s]: the control period
        ``step`` uses when it is not given one."""
        if method not in METHODS:
            raise ConfigError(f"clik.method={method!r} not allowed; allowed: {list(METHODS)}")
        self.model = copy.deepcopy(model)
        self.joints = select_joints(self.model, joints)
        self.site_id = mujoco.mj_name2id(self.model, mujoco.mjtObj.mjOBJ_SITE, site)
        if self.site_id < 0:
            raise ConfigError(f"clik.site={site!r} is not a site of the model")
        self.orientation = bool(orientation)
        self.task_dim = 6 if self.orientation else 3
        k = np.asarray(gain, dtype=float)
        if k.shape not in ((), (self.task_dim,)) or not np.all(k > 0):
            raise ConfigError(
                f"clik.gain={gain!r} not allowed; expected > 0, scalar or {self.task_dim} values"
            )
        k = np.broadcast_to(k, (self.task_dim,)).copy()
        if not damping >= 0:
            raise ConfigError(f"clik.damping={damping!r} not allowed; expected >= 0")
        if not orientation_weight > 0:
            raise ConfigError(f"clik.orientation_weight={orientation_weight!r}: expected > 0")
        self.gain = k  # (m,)
        self.method = method
        self.damping = float(damping)
        self.orientation_weight = float(orientation_weight)
        self.clip_to_limits = bool(clip_to_limits)
        if dt is not None and not dt > 0:
            raise ConfigError(f"clik.dt={dt!r} not allowed; expected > 0 [s]")
        self.dt = dt
        self._data: list[mujoco.MjData] = []
        self.q_r = np.zeros((0, self.joints.n))
        self.dq_r = np.zeros((0, self.joints.n))
        self._first = True

    @property
    def n_runs(self) -> int:
        return self.q_r.shape[0]

    def reset(self, q_r0: np.ndarray, hold: np.ndarray | None = None) -> None:
        """Start B runs from q_r0 (B, n) [rad]; ``hold``: qpos (nq,) or (B, nq) for the rest."""
        q_r0 = np.atleast_2d(np.asarray(q_r0, dtype=float))
        if q_r0.ndim != 2 or q_r0.shape[1] != self.joints.n:
            raise ConfigError(
                f"clik q_r0: shape {q_r0.shape} not allowed; expected (B, {self.joints.n})"
            )
        n_runs = q_r0.shape[0]
        qpos = hold_configuration(self.model, hold, n_runs)
        while len(self._data) < n_runs:
            self._data.append(mujoco.MjData(self.model))
        del self._data[n_runs:]
        for b, data in enumerate(self._data):
            data.qpos[:] = qpos[b]
        self.q_r = self._clip(q_r0.copy())
        self.dq_r = np.zeros_like(self.q_r)
        self._first = True

    def _clip(self, q: np.ndarray) -> np.ndarray:
        if self.clip_to_limits:
            return np.clip(q, self.joints.lower, self.joints.upper)
        return q

    def _kinematics(self, b: int, q: np.ndarray) -> mujoco.MjData:
        data = self._data[b]
        data.qpos[self.joints.qpos_adr] = q
        mujoco.mj_kinematics(self.model, data)
        mujoco.mj_comPos(self.model, data)
        return data

    def _check(self, q: np.ndarray) -> np.ndarray:
        q = np.asarray(q, dtype=float)
        if q.shape != (self.n_runs, self.joints.n):
            raise ConfigError(f"clik q: shape {q.shape}; expected ({self.n_runs}, {self.joints.n})")
        return q

    def forward_kinematics(self, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Site position κ(q) [m] (B, 3) and orientation quaternion (B, 4) at joint positions q."""
        q = self._check(q)
        pos, quat = np.empty((self.n_runs, 3)), np.empty((self.n_runs, 4))
        for b in range(self.n_runs):
            data = self._kinematics(b, q[b])
            pos[b] = data.site_xpos[self.site_id]
            mujoco.mju_mat2Quat(quat[b], data.site_xmat[self.site_id])
        return pos, quat

    def jacobian(self, q: np.ndarray) -> np.ndarray:
        """Site Jacobian over the active joints (B, 3, n) [m/rad], or (B, 6, n) with orientation
        (rows 3..5 the world-frame angular Jacobian [rad/rad], unweighted)."""
        return self._task(self._check(q), None, None)[1]

    def _task(
        self, q: np.ndarray, x_r: np.ndarray | None, quat_r: np.ndarray | None
    ) -> tuple[np.ndarray, np.ndarray]:
        """Task error e_c (B, m) (zeros when x_r is None) and Jacobian (B, m, n) at q."""
        nv = self.model.nv
        jacp, jacr = np.zeros((3, nv)), np.zeros((3, nv))
        err = np.zeros((self.n_runs, self.task_dim))
        jac = np.zeros((self.n_runs, self.task_dim, self.joints.n))
        dofs = self.joints.dof_adr
        for b in range(self.n_runs):
            data = self._kinematics(b, q[b])
            mujoco.mj_jacSite(
                self.model, data, jacp, jacr if self.orientation else None, self.site_id
            )
            jac[b, :3] = jacp[:, dofs]
            if x_r is not None:
                err[b, :3] = x_r[b] - data.site_xpos[self.site_id]
            if self.orientation:
                jac[b, 3:] = jacr[:, dofs]
                if quat_r is not None:
                    quat, local = np.empty(4), np.empty(3)
                    mujoco.mju_mat2Quat(quat, data.site_xmat[self.site_id])
                    mujoco.mju_subQuat(local, quat_r[b], quat)  # quat * exp(local) = quat_r
                    err[b, 3:] = data.site_xmat[self.site_id].reshape(3, 3) @ local
        return err, jac

    def rate(self, err: np.ndarray, jac: np.ndarray, dx_r: np.ndarray | None) -> np.ndarray:
        """q̇_r (B, n) [rad/s] from the task error (B, m) and Jacobian (B, m, n), eq. (60) or DLS."""
        w = np.ones(self.task_dim)
        if self.orientation:
            w[3:] = self.orientation_weight
        err, jac = err * w, jac * w[:, None]
        if self.method == "transpose":
            return np.einsum("bmn,bm->bn", jac, self.gain * err)
        v = self.gain * err if dx_r is None else dx_r * w + self.gain * err
        jjt = jac @ jac.transpose(0, 2, 1) + self.damping**2 * np.eye(self.task_dim)
        return np.einsum("bmn,bm->bn", jac, np.linalg.solve(jjt, v[..., None])[..., 0])

    def step(
        self,
        x_r: np.ndarray,
        dt: float | None = None,
        dx_r: np.ndarray | None = None,
        quat_r: np.ndarray | None = None,
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """One control step toward x_r (B, 3) [m] (and quat_r (B, 4) with orientation) over dt [s]
        (default: the constructor's ``dt``).

        ``dx_r`` (B, 3 or 6) [m/s]: optional velocity feedforward, "dls" only.
        Returns copies of (q_r (B, n) [rad], q̇_r (B, n) [rad/s], q̈_r (B, n) [rad/s²]).
        """
        dt = self.dt if dt is None else dt
        if dt is None or not dt > 0:
            raise ConfigError(f"clik dt={dt!r} not allowed; expected > 0 [s]")
        x_r = np.asarray(x_r, dtype=float)
        if x_r.shape != (self.n_runs, 3):
            raise ConfigError(f"clik x_r: shape {x_r.shape}; expected ({self.n_runs}, 3)")
        if self.orientation and quat_r is None:
            raise ConfigError("clik quat_r: required when orientation=True")
        if dx_r is not None and self.method != "dls":
            raise ConfigError("clik dx_r: velocity feedforward is only allowed with method='dls'")
        err, jac = self._task(self.q_r, x_r, None if quat_r is None else np.asarray(quat_r, float))
        q_next = self._clip(self.q_r + dt * self.rate(err, jac, dx_r))
        dq_r = (q_next - self.q_r) / dt
        ddq_r = np.zeros_like(dq_r) if self._first else (dq_r - self.dq_r) / dt
        self.q_r, self.dq_r, self._first = q_next, dq_r, False
        return self.q_r.copy(), dq_r.copy(), ddq_r
