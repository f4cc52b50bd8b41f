"""Closed-loop inverse kinematics, paper eq. (60) and Fig. 3."""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import mujoco
import numba
import numpy as np

from admittance_bench.control.ranges import arguments
from admittance_bench.errors import invalid
from admittance_bench.kinematics.chain import SiteChain
from admittance_bench.kinematics.joints import JointSelection, hold_configuration, select_joints

METHODS = ("transpose", "dls")


class Clik:
    """CLIK of one site over the active joints, batched over B independent runs.

    Maps the modified reference x_r (Cartesian, from the outer loop) to the joint reference
    (q_r, q̇_r, q̈_r) of the inner loop:

    - ``method="transpose"`` (the paper's eq. (60)):  q̇_r = K_a Jᵀ(q_r) e_c
    - ``method="dls"`` (damped least squares):        q̇_r = Jᵀ (J Jᵀ + λ² I)⁻¹ (ẋ_r + K_a e_c)

    with e_c = x_r − κ(q_r) the task error of the site (position [m]; optionally also the
    orientation
    error [rad], as a world-frame rotation vector), J the site Jacobian over the active joints.

    Integration (explicit Euler at the control rate): at each ``step`` the error and Jacobian are
    evaluated at the current q_r,k, then q_r,k+1 = clip(q_r,k + dt q̇_r,k) to the joint ranges. The
    returned q̇_r is the rate actually applied, (q_r,k+1 − q_r,k)/dt, so it is zero into a limit,
    and
    q̈_r is its backward difference (zero at the first step after ``reset``). ``step`` returns
    q_r,k+1.

    The kinematics (κ(q_r) and J(q_r)) come from ``SiteChain`` (kinematics/chain.py): the site's
    serial chain compiled with numba from arrays of the model, batched over the B runs, the pose
    bit-identical to MuJoCo's mj_kinematics; the simulation's MjData is never touched. Joints of the
    model that are not active are held at the configuration given to ``reset`` (qpos0 by default).
    The
    orientation error, the transpose rate, the DLS solve and the integration are small numba kernels
    too (one run per loop iteration, IEEE operations in the written order: a run in a batch gives
    the
    bits it gives alone).
    """

    # the settings ``check_parameters`` derives from the constructor's parameters
    model: mujoco.MjModel
    joints: JointSelection
    site_id: int
    orientation: bool
    task_dim: int
    gain: np.ndarray
    method: str
    damping: float
    orientation_weight: float
    clip_to_limits: bool
    dt: float | None
    chain: SiteChain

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
        params = {k: v for k, v in locals().items() if k != "self"}
        vars(self).update(self.check_parameters(**params))
        self._weight = np.ones(self.task_dim)  # (m,) task-row weights
        self._weight[3:] = self.orientation_weight
        self.hold = np.zeros((0, model.nq))  # (B, nq): the configuration of the held joints
        self.q_r = np.zeros((0, self.joints.n))
        self.dq_r = np.zeros((0, self.joints.n))
        self._first = True

    @classmethod
    def check_parameters(cls, **params: Any) -> dict[str, Any]:
        """The constructor's settings, or the ``ConfigError`` of the first bad parameter; the
        check before a run calls it without building the controller. The joints and the site are
        looked up in ``model`` and the site's chain is read from it (``SiteChain``: a few arrays,
        its compiled kinematics run only when CLIK steps)."""
        p = arguments(cls, params)
        model, method, gain = p["model"], p["method"], p["gain"]
        if method not in METHODS:
            raise invalid("clik.method", method, f"one of {list(METHODS)}")
        joints = select_joints(model, p["joints"])
        site_id = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SITE, p["site"])
        if site_id < 0:
            raise invalid("clik.site", p["site"], "a site of the model")
        orientation = bool(p["orientation"])
        task_dim = 6 if orientation else 3
        k = np.asarray(gain, dtype=float)
        if k.shape not in ((), (task_dim,)) or not np.all(k > 0):
            raise invalid("clik.gain", gain, f"> 0, a scalar or {task_dim} values")
        k = np.broadcast_to(k, (task_dim,)).copy()
        damping, orientation_weight, dt = p["damping"], p["orientation_weight"], p["dt"]
        if not damping >= 0:
            raise invalid("clik.damping", damping, ">= 0 [m]")
        if not orientation_weight > 0:
            raise invalid("clik.orientation_weight", orientation_weight, "> 0 [m/rad]")
        if dt is not None and not dt > 0:
            raise invalid("clik.dt", dt, "> 0 [s]")
        return {
            "model": model, "joints": joints, "site_id": site_id, "orientation": orientation,
            "task_dim": task_dim, "gain": k, "method": method, "damping": float(damping),
            "orientation_weight": float(orientation_weight),
            "clip_to_limits": bool(p["clip_to_limits"]), "dt": dt,
            "chain": SiteChain(model, site_id, joints),
        }  # fmt: skip

    @property
    def n_runs(self) -> int:
        return self.q_r.shape[0]

    def reset(self, q_r0: np.ndarray, hold: np.ndarray | None = None) -> None:
        """Start B runs from q_r0 (B, n) [rad]; ``hold``: qpos (nq,) or (B, nq) for the rest."""
        q_r0 = np.atleast_2d(np.asarray(q_r0, dtype=float))
        if q_r0.ndim != 2 or q_r0.shape[1] != self.joints.n:
            raise invalid("q_r0.shape", q_r0.shape, f"(B, {self.joints.n})")
        self.hold = hold_configuration(self.model, hold, q_r0.shape[0])  # (B, nq)
        self.q_r = self._clip(q_r0.copy())  # (B, n) [rad], updated in place by ``step``
        self.dq_r = np.zeros_like(self.q_r)  # (B, n) [rad/s], likewise
        self._ddq_r = np.zeros_like(self.q_r)  # (B, n) [rad/s²]
        self._first = True

    def _clip(self, q: np.ndarray) -> np.ndarray:
        if self.clip_to_limits:
            return np.clip(q, self.joints.lower, self.joints.upper)
        return q

    def _check(self, q: np.ndarray) -> np.ndarray:
        q = np.asarray(q, dtype=float)
        if q.shape != (self.n_runs, self.joints.n):
            raise invalid("q.shape", q.shape, f"({self.n_runs}, {self.joints.n})")
        return q

    def _quats(self, xmat: np.ndarray) -> np.ndarray:
        """Unit quaternions (B, 4) of rotation matrices (B, 3, 3), as mju_mat2Quat gives them."""
        quat = np.empty((xmat.shape[0], 4))
        for b in range(xmat.shape[0]):
            mujoco.mju_mat2Quat(quat[b], xmat[b].ravel())
        return quat

    def forward_kinematics(self, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Site position κ(q) [m] (B, 3) and orientation quaternion (B, 4) at joint positions q."""
        pos, xmat, _, _ = self.chain.solve(self.hold, self._check(q))
        return pos.copy(), self._quats(xmat)

    def _task(
        self, q: np.ndarray, x_r: np.ndarray | None, quat_r: np.ndarray | None
    ) -> tuple[np.ndarray, np.ndarray]:
        """Task error e_c (B, m) (zeros when x_r is None) and Jacobian (B, m, n) at q; the
        Jacobian is a view of the chain's buffer, valid until its next solve."""
        chain = self.chain
        chain.run(self.hold, q)
        pos, xmat = chain.pos, chain.xmat
        if not self.orientation:
            err = np.zeros((self.n_runs, 3)) if x_r is None else x_r - pos
            return err, chain.jacp
        err = np.zeros((self.n_runs, 6))
        if x_r is not None:
            err[:, :3] = x_r - pos
            if quat_r is not None:
                orientation_error(chain.quat, quat_r, xmat, err)
        return err, self.chain.jac

    def rate(self, err: np.ndarray, jac: np.ndarray, dx_r: np.ndarray | None) -> np.ndarray:
        """q̇_r (B, n) [rad/s] from the task error (B, m) and Jacobian (B, m, n), eq. (60) or
        DLS."""
        if self.orientation:
            err, jac = err * self._weight, jac * self._weight[:, None]
        if self.method == "transpose":
            return transpose_rate(np.asarray(jac, float), self.gain, np.asarray(err, float))
        v = self.gain * err if dx_r is None else dx_r * self._weight + self.gain * err
        rate, singular = dls_rate(np.asarray(jac, float), np.asarray(v, float), self.damping**2)
        if singular >= 0:
            raise np.linalg.LinAlgError(
                f"clik: J Jᵀ + λ² I is singular in run {singular} (clik.damping={self.damping:g}: "
                "a damping > 0 keeps it invertible)"
            )
        return rate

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
        q_r, dq_r, ddq_r = self.advance(x_r, dt, dx_r, quat_r)
        return q_r.copy(), dq_r.copy(), ddq_r.copy()

    def advance(
        self,
        x_r: np.ndarray,
        dt: float | None = None,
        dx_r: np.ndarray | None = None,
        quat_r: np.ndarray | None = None,
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``step``, returning CLIK's own (q_r, q̇_r, q̈_r) arrays, not copies: valid until the
        next step or reset (for a caller that copies them out at once)."""
        dt = self.dt if dt is None else dt
        if dt is None or not dt > 0:
            raise invalid("dt", dt, "> 0 [s]")
        x_r = np.asarray(x_r, dtype=float)
        if x_r.shape != (self.n_runs, 3):
            raise invalid("x_r.shape", x_r.shape, f"({self.n_runs}, 3)")
        if self.orientation and quat_r is None:
            raise invalid("quat_r", None, "a (B, 4) quaternion when orientation=True")
        if dx_r is not None and self.method != "dls":
            raise invalid("dx_r", "given", "None unless clik.method=dls (velocity feedforward)")
        err, jac = self._task(self.q_r, x_r, None if quat_r is None else np.asarray(quat_r, float))
        integrate(
            self.q_r, self.rate(err, jac, dx_r), float(dt), self.joints.lower,
            self.joints.upper, self.clip_to_limits, self.dq_r, self._ddq_r, self._first,
        )  # fmt: skip
        self._first = False
        return self.q_r, self.dq_r, self._ddq_r


@numba.njit(cache=True)
def transpose_rate(jac, gain, err):
    """Eq. (60): q̇_r[b, i] = Σ_m jac[b, m, i] K_a[m] e_c[b, m], (B, m, n), (m,), (B, m) → (B,
    n)."""
    n_runs, m, n = jac.shape
    out = np.zeros((n_runs, n))
    for b in range(n_runs):
        for r in range(m):
            ke = gain[r] * err[b, r]
            for i in range(n):
                out[b, i] += jac[b, r, i] * ke
    return out


@numba.njit(cache=True)
def integrate(q, rate, dt, lower, upper, clip, dq, ddq, first):
    """Explicit Euler of q̇_r over dt [s] in place, all (B, n): q ← q + dt q̇_r (clipped to
    [lower, upper] when ``clip``), dq ← the rate applied, (q_next − q)/dt, and ddq ← its backward
    difference (dq_next − dq)/dt (zeros when ``first``)."""
    n_runs, n = q.shape
    for b in range(n_runs):
        for i in range(n):
            v = q[b, i] + dt * rate[b, i]
            if clip:
                if v < lower[i]:
                    v = lower[i]
                elif v > upper[i]:
                    v = upper[i]
            applied = (v - q[b, i]) / dt
            ddq[b, i] = 0.0 if first else (applied - dq[b, i]) / dt
            q[b, i], dq[b, i] = v, applied


@numba.njit(cache=True)
def dls_rate(jac, v, damping2):
    """Damped least squares: q̇_r[b] = J_bᵀ (J_b J_bᵀ + λ² I)⁻¹ v_b for jac (B, m, n), v (B, m),
    λ² = ``damping2`` [m²], by Gaussian elimination with partial pivoting (m <= 6). Returns
    (q̇_r (B, n), the first run whose matrix is singular, or -1)."""
    n_runs, m, n = jac.shape
    out = np.zeros((n_runs, n))
    a = np.empty((m, m))
    y = np.empty(m)
    for b in range(n_runs):
        for r in range(m):
            for c in range(m):
                acc = 0.0
                for i in range(n):
                    acc += jac[b, r, i] * jac[b, c, i]
                a[r, c] = acc + (damping2 if r == c else 0.0)
            y[r] = v[b, r]
        for col in range(m):  # forward elimination, the largest pivot of the column first
            pivot = col
            for r in range(col + 1, m):
                if abs(a[r, col]) > abs(a[pivot, col]):
                    pivot = r
            if a[pivot, col] == 0.0:
                return out, b
            if pivot != col:
                for c in range(m):
                    a[col, c], a[pivot, c] = a[pivot, c], a[col, c]
                y[col], y[pivot] = y[pivot], y[col]
            for r in range(col + 1, m):
                f = a[r, col] / a[col, col]
                for c in range(col, m):
                    a[r, c] -= f * a[col, c]
                y[r] -= f * y[col]
        for r in range(m - 1, -1, -1):  # back substitution
            acc = y[r]
            for c in range(r + 1, m):
                acc -= a[r, c] * y[c]
            y[r] = acc / a[r, r]
        for r in range(m):
            for i in range(n):
                out[b, i] += jac[b, r, i] * y[r]
    return out, -1


@numba.njit(cache=True)
def orientation_error(quat, quat_r, xmat, err):
    """The orientation rows of e_c in place: err[b, 3:6] = xmat_b · log(quat_b⁻¹ ⊗ quat_r,b), the
    world-frame rotation vector [rad] that turns the site's orientation quat (B, 4) (w, x, y, z)
    into quat_r (B, 4) (mju_subQuat's local vector, rotated to the world by xmat (B, 3, 3)); the
    shorter way round (angle in (−π, π]). err is (B, 6)."""
    for b in range(quat.shape[0]):
        a0, a1, a2, a3 = quat[b, 0], -quat[b, 1], -quat[b, 2], -quat[b, 3]  # quat⁻¹ (unit)
        b0, b1, b2, b3 = quat_r[b, 0], quat_r[b, 1], quat_r[b, 2], quat_r[b, 3]
        w = a0 * b0 - a1 * b1 - a2 * b2 - a3 * b3
        x = a0 * b1 + a1 * b0 + a2 * b3 - a3 * b2
        y = a0 * b2 - a1 * b3 + a2 * b0 + a3 * b1
        z = a0 * b3 + a1 * b2 - a2 * b1 + a3 * b0
        sin_half = np.sqrt(x * x + y * y + z * z)
        if sin_half < 1e-15:  # mjMINVAL: no rotation
            l0 = l1 = l2 = 0.0
        else:
            angle = 2.0 * np.arctan2(sin_half, w)
            if angle > np.pi:
                angle -= 2.0 * np.pi
            s = angle / sin_half
            l0, l1, l2 = x * s, y * s, z * s
        for r in range(3):
            err[b, 3 + r] = xmat[b, r, 0] * l0 + xmat[b, r, 1] * l1 + xmat[b, r, 2] * l2
