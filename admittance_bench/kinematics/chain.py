"""Forward kinematics and site Jacobian of one serial chain, compiled with numba."""

from __future__ import annotations

from collections.abc import Sequence

import mujoco
import numba
import numpy as np

from admittance_bench.errors import invalid
from admittance_bench.kinematics.joints import JointSelection, select_joints

HINGE = int(mujoco.mjtJoint.mjJNT_HINGE)
SLIDE = int(mujoco.mjtJoint.mjJNT_SLIDE)
MINVAL = 1e-15  # mjMINVAL: below it a norm is treated as zero (mju_normalize4)

# columns of the packed model arrays the kernel reads (``SiteChain.arrays``)
POS, QUAT = 0, 3  # body (nb, 7) and site (7,): pos [m] at 0..2, quat (w, x, y, z) at 3..6
JNT_POS, JNT_AXIS, JNT_QPOS0 = 0, 3, 6  # joint floats (nj, 7): pos [m], axis, qpos0 [rad or m]
JNT_TYPE, JNT_ADR, JNT_COL = 0, 1, 2  # joint ints (nj, 3): HINGE or SLIDE, qposadr, column (-1)


class SiteChain:
    """FK and Jacobian of ``site`` over the 1-dof ``joints``, batched over configurations.

    ``SiteChain`` computes, for B configurations at once, what ``mj_kinematics`` + ``mj_jacSite``
    compute for one site, but only along the chain of bodies from the world to the site's body and
    from arrays extracted once from the ``MjModel`` (it holds no ``MjData``). The operations mirror
    MuJoCo's ``mj_kinematics`` in order:

    - body:   xpos = parent_xpos + parent_xmat · body_pos,  xquat = parent_xquat ⊗ body_quat
      (a child of the world takes body_pos and body_quat as they are);
    - joint:  xanchor = rot(xquat, jnt_pos) + xpos,  xaxis = rot(xquat, jnt_axis), then
      slide:  xpos += xaxis (q − qpos0);
      hinge:  xquat ⊗= axisAngle(jnt_axis, q − qpos0),  xpos = xanchor − rot(xquat, jnt_pos);
    - then xquat is normalized and xmat = mat(xquat);
    - site:   site_xpos = xpos + xmat · site_pos,  site_xmat = mat(xquat ⊗ site_quat).

    Jacobian columns (world frame, for the joints asked for): hinge jacp = xaxis × (site_xpos −
    xanchor), jacr = xaxis; slide jacp = xaxis, jacr = 0; a joint not on the chain gives zeros. This
    is mathematically ``mj_jacSite`` (which goes through cdof and the subtree centre of mass
    instead).

    ``point_jacobian`` evaluates the same columns from derived fields a simulation already has
    (``xaxis``, ``xanchor``, ``site_xpos`` of an MjData or a batch), for τ_e = Jᵀ f_e.

    The quaternion products, normalization and quaternion-to-matrix conversion group their terms as
    MuJoCo 4.0's library does, so the pose is bit-identical to ``mj_kinematics`` there (tested); the
    Jacobian agrees with ``mj_jacSite`` to rounding (~1e-16).

    Only hinge and slide joints are supported on the chain; a ball or free joint, or a mocap body,
    is a
    ``ConfigError``. The kernels are compiled with ``numba.njit(cache=True)`` (no fastmath: IEEE
    operations in the order written, one configuration per loop iteration, so a row of a batch gives
    the same bits as the same configuration alone).
    """

    def __init__(
        self, model: mujoco.MjModel, site: str | int, joints: Sequence[str] | JointSelection
    ) -> None:
        """``site``: name or id; ``joints``: names (hinge or slide) or a ``JointSelection``, in
        the order of the Jacobian's columns."""
        sid = site if isinstance(site, int) else mujoco.mj_name2id(model, _SITE, site)
        if not 0 <= sid < model.nsite:
            raise invalid("site", site, "a site of the model")
        self.joints = joints if isinstance(joints, JointSelection) else select_joints(model, joints)
        self.site_id = int(sid)
        self.nq = int(model.nq)
        path = _path(model, int(model.site_bodyid[sid]))  # body ids, world's child first
        jnt_ids = {int(j): i for i, j in enumerate(_joint_ids(model, self.joints))}
        body_j = [0]
        jnt_f, jnt_i = [], []
        for body in path:
            for jid in range(
                model.body_jntadr[body], model.body_jntadr[body] + model.body_jntnum[body]
            ):
                kind = int(model.jnt_type[jid])
                if kind not in (HINGE, SLIDE):
                    name, what = mujoco.mj_id2name(model, _JOINT, jid), mujoco.mjtJoint(kind).name
                    raise invalid(
                        "site",
                        site,
                        "a site whose chain has only hinge and slide joints",
                        f"joint {name!r} on its chain is {what}",
                    )
                adr = int(model.jnt_qposadr[jid])
                jnt_f.append([*model.jnt_pos[jid], *model.jnt_axis[jid], model.qpos0[adr]])
                jnt_i.append([kind, adr, jnt_ids.get(jid, -1)])
            body_j.append(len(jnt_f))
        self.path = np.asarray(path, dtype=np.int64)  # (nb,)
        # (nb, 7): body_pos, body_quat of the chain's bodies (columns POS, QUAT)
        self.body_f = np.ascontiguousarray(
            np.hstack([model.body_pos[path], model.body_quat[path]]), dtype=np.float64
        )
        self.body_j = np.asarray(
            body_j, dtype=np.int64
        )  # (nb + 1,): joints of body k: [j_k, j_k+1)
        self.jnt_f = np.asarray(jnt_f, dtype=np.float64).reshape(-1, 7)  # JNT_POS, _AXIS, _QPOS0
        self.jnt_i = np.asarray(jnt_i, dtype=np.int64).reshape(-1, 3)  # JNT_TYPE, _ADR, _COL
        self.site_f = np.concatenate([model.site_pos[sid], model.site_quat[sid]])  # (7,) POS, QUAT
        self.active_adr = np.ascontiguousarray(self.joints.qpos_adr, dtype=np.int64)  # (n,)
        # what the kernel reads of the model, in the order ``solve_chain`` unpacks it
        self.arrays = (
            self.active_adr,
            self.body_f,
            self.body_j,
            self.jnt_f,
            self.jnt_i,
            self.site_f,
        )
        self._alloc(0)

    @property
    def n(self) -> int:
        return self.joints.n

    def _alloc(self, n_runs: int) -> None:
        self.pos = np.zeros((n_runs, 3))  # site position [m]
        self.xmat = np.zeros((n_runs, 3, 3))  # site orientation (rotation matrix)
        self.quat = np.zeros((n_runs, 4))  # site orientation (unit quaternion w, x, y, z)
        self.jac = np.zeros((n_runs, 6, self.n))  # rows 0..2 jacp [m/rad], 3..5 jacr [rad/rad]
        self.jacp, self.jacr = self.jac[:, :3], self.jac[:, 3:]  # (B, 3, n) views
        self.out = (self.pos, self.xmat, self.quat, self.jac)  # what the kernel writes

    def solve(
        self, qpos: np.ndarray, active: np.ndarray | None = None
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """Site pose and Jacobian at B configurations qpos (B, nq) [rad or m]; ``active`` (B, n),
        if given, replaces the chain joints' coordinates of qpos (qpos itself is not written).

        Returns views of buffers the next call overwrites: pos (B, 3) [m], xmat (B, 3, 3),
        jacp (B, 3, n) [m/rad], jacr (B, 3, n) [rad/rad]; ``self.quat`` (B, 4) holds the site
        quaternion and ``self.jac`` (B, 6, n) both Jacobians stacked.
        """
        qpos = np.asarray(qpos, dtype=np.float64)
        n_runs = qpos.shape[0]
        if qpos.shape != (n_runs, self.nq):
            raise invalid("qpos.shape", qpos.shape, f"(B, {self.nq})")
        if active is None:
            active = qpos[:, self.active_adr]
        elif active.shape != (n_runs, self.n):
            raise invalid("active.shape", active.shape, f"({n_runs}, {self.n})")
        self.run(qpos, active)
        return self.pos, self.xmat, self.jacp, self.jacr

    def run(self, qpos: np.ndarray, active: np.ndarray) -> None:
        """``solve`` without its checks (float64 qpos (B, nq) and active (B, n)), for a caller
        that validated them: fills ``pos``, ``xmat``, ``quat``, ``jac`` (``jacp``, ``jacr``)."""
        if self.pos.shape[0] != qpos.shape[0]:
            self._alloc(qpos.shape[0])
        solve_chain(qpos, active, self.arrays, self.out)


def point_jacobian(
    xaxis: np.ndarray,
    xanchor: np.ndarray,
    site_xpos: np.ndarray,
    site: int,
    joints: np.ndarray,
    slide: np.ndarray,
) -> np.ndarray:
    """Position Jacobian of a site from a simulation's derived fields [m/rad]:
    J[..., :, i] = xaxis_j × (site_xpos − xanchor_j) for a hinge j = joints[i], xaxis_j for a
    slide joint (mj_jacSite's value, to rounding).

    ``xaxis``, ``xanchor`` (njnt, 3) or (B, njnt, 3) [-, m]: every joint's world axis and anchor
    (an MjData's or a batch's fields); ``site_xpos`` (nsite, 3) or (B, nsite, 3) [m]; ``site``: the
    site id; ``joints`` (n,) int: joint ids, on the site's chain; ``slide`` (n,) bool: which of
    them slide. Returns (3, n) or (B, 3, n). Compiled; one row per loop iteration, so a row of a
    batch gives the bits of the same row alone.
    """
    if xaxis.ndim == 2:
        return joint_jacobian(xaxis[None], xanchor[None], site_xpos[None], site, joints, slide)[0]
    return joint_jacobian(xaxis, xanchor, site_xpos, site, joints, slide)


_SITE, _JOINT = mujoco.mjtObj.mjOBJ_SITE, mujoco.mjtObj.mjOBJ_JOINT


def _joint_ids(model: mujoco.MjModel, joints: JointSelection) -> list[int]:
    return [mujoco.mj_name2id(model, _JOINT, name) for name in joints.names]


def _path(model: mujoco.MjModel, body: int) -> list[int]:
    """Bodies from the world's child down to ``body``; ConfigError on a mocap or free body."""
    path = []
    while body > 0:
        name = mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_BODY, body)
        if model.body_mocapid[body] >= 0:
            raise invalid("body", name, "a chain without mocap bodies", "a mocap body")
        path.append(body)
        body = int(model.body_parentid[body])
    return path[::-1]


# ----------------------------------------------------------------- the compiled kernels (numba)


@numba.njit(cache=True)
def _rot(q0, q1, q2, q3, v0, v1, v2):
    """mju_rotVecQuat: the vector v rotated by the unit quaternion q."""
    if v0 == 0 and v1 == 0 and v2 == 0:
        return 0.0, 0.0, 0.0
    if q0 == 1 and q1 == 0 and q2 == 0 and q3 == 0:
        return v0, v1, v2
    t0 = q0 * v0 + q2 * v2 - q3 * v1
    t1 = q0 * v1 + q3 * v0 - q1 * v2
    t2 = q0 * v2 + q1 * v1 - q2 * v0
    return (
        v0 + 2 * (q2 * t2 - q3 * t1),
        v1 + 2 * (q3 * t0 - q1 * t2),
        v2 + 2 * (q1 * t1 - q2 * t0),
    )


@numba.njit(cache=True)
def _mul(a0, a1, a2, a3, b0, b1, b2, b3):
    """mju_mulQuat: a ⊗ b (terms summed in pairs, as MuJoCo's library does)."""
    return (
        (a0 * b0 - a1 * b1) - (a2 * b2 + a3 * b3),
        (a0 * b1 + a1 * b0) + (a2 * b3 - a3 * b2),
        (a0 * b2 - a1 * b3) + (a2 * b0 + a3 * b1),
        (a0 * b3 + a1 * b2) + (a3 * b0 - a2 * b1),
    )


@numba.njit(cache=True)
def _normalize(q0, q1, q2, q3):
    """mju_normalize4."""
    norm = np.sqrt((q0 * q0 + q1 * q1) + (q2 * q2 + q3 * q3))
    if norm < MINVAL:
        return 1.0, 0.0, 0.0, 0.0
    if abs(norm - 1) > MINVAL:
        inv = 1 / norm
        return q0 * inv, q1 * inv, q2 * inv, q3 * inv
    return q0, q1, q2, q3


@numba.njit(cache=True)
def _mat(q0, q1, q2, q3, out):
    """mju_quat2Mat into out (3, 3)."""
    if q0 == 1 and q1 == 0 and q2 == 0 and q3 == 0:
        out[:] = 0.0
        out[0, 0] = out[1, 1] = out[2, 2] = 1.0
        return
    q00, q01, q02, q03 = q0 * q0, q0 * q1, q0 * q2, q0 * q3
    q11, q12, q13 = q1 * q1, q1 * q2, q1 * q3
    q22, q23, q33 = q2 * q2, q2 * q3, q3 * q3
    out[0, 0] = (q00 - q22) + (q11 - q33)
    out[1, 1] = (q00 + q22) - (q11 + q33)
    out[2, 2] = (q00 - q22) - (q11 - q33)
    out[0, 1] = 2 * (q12 - q03)
    out[0, 2] = 2 * (q13 + q02)
    out[1, 0] = 2 * (q12 + q03)
    out[1, 2] = 2 * (q23 - q01)
    out[2, 0] = 2 * (q13 - q02)
    out[2, 1] = 2 * (q23 + q01)


@numba.njit(cache=True)
def solve_chain(qpos, active, arrays, out):
    """The kernel of ``SiteChain.solve``: per configuration b, the chain's FK (in MuJoCo's order)
    then the Jacobian columns. ``arrays`` = (active_adr, body_f, body_j, jnt_f, jnt_i, site_f) of
    a ``SiteChain``; writes ``out`` = (pos (B, 3), xmat (B, 3, 3), quat (B, 4), jac (B, 6, n))."""
    active_adr, body_f, body_j, jnt_f, jnt_i, site_f = arrays
    pos, xmat, quat, jac = out
    n_runs, n = qpos.shape[0], jac.shape[2]
    nb = body_f.shape[0]
    m = np.empty((3, 3))  # the current body's xmat
    for b in range(n_runs):
        m[:] = 0.0  # the world's frame (a site on the world body has no chain)
        m[0, 0] = m[1, 1] = m[2, 2] = 1.0
        jac[b] = 0.0
        px, py, pz = 0.0, 0.0, 0.0
        q0, q1, q2, q3 = 1.0, 0.0, 0.0, 0.0
        for k in range(nb):
            bx, by, bz = body_f[k, POS], body_f[k, POS + 1], body_f[k, POS + 2]
            r0, r1, r2, r3 = (
                body_f[k, QUAT],
                body_f[k, QUAT + 1],
                body_f[k, QUAT + 2],
                body_f[k, QUAT + 3],
            )
            if k == 0:  # a child of the world
                px, py, pz = bx, by, bz
                q0, q1, q2, q3 = r0, r1, r2, r3
            else:
                px = m[0, 0] * bx + m[0, 1] * by + m[0, 2] * bz + px
                py = m[1, 0] * bx + m[1, 1] * by + m[1, 2] * bz + py
                pz = m[2, 0] * bx + m[2, 1] * by + m[2, 2] * bz + pz
                q0, q1, q2, q3 = _mul(q0, q1, q2, q3, r0, r1, r2, r3)
            for j in range(body_j[k], body_j[k + 1]):
                kind, adr, col = jnt_i[j, JNT_TYPE], jnt_i[j, JNT_ADR], jnt_i[j, JNT_COL]
                jx, jy, jz = jnt_f[j, JNT_POS], jnt_f[j, JNT_POS + 1], jnt_f[j, JNT_POS + 2]
                ux, uy, uz = jnt_f[j, JNT_AXIS], jnt_f[j, JNT_AXIS + 1], jnt_f[j, JNT_AXIS + 2]
                value = qpos[b, adr]
                for i in range(n):
                    if active_adr[i] == adr:
                        value = active[b, i]
                ax, ay, az = _rot(q0, q1, q2, q3, ux, uy, uz)
                cx, cy, cz = _rot(q0, q1, q2, q3, jx, jy, jz)
                cx, cy, cz = cx + px, cy + py, cz + pz
                angle = value - jnt_f[j, JNT_QPOS0]
                if kind == SLIDE:
                    px, py, pz = px + ax * angle, py + ay * angle, pz + az * angle
                else:  # mju_axisAngle2Quat, then the off-centre correction
                    if angle == 0:
                        l0, l1, l2, l3 = 1.0, 0.0, 0.0, 0.0
                    else:
                        s = np.sin(angle * 0.5)
                        l0, l1, l2, l3 = np.cos(angle * 0.5), ux * s, uy * s, uz * s
                    q0, q1, q2, q3 = _mul(q0, q1, q2, q3, l0, l1, l2, l3)
                    vx, vy, vz = _rot(q0, q1, q2, q3, jx, jy, jz)
                    px, py, pz = cx - vx, cy - vy, cz - vz
                if col >= 0:  # axis and anchor kept in the column until the site is known
                    jac[b, 0, col], jac[b, 1, col], jac[b, 2, col] = cx, cy, cz
                    jac[b, 3, col], jac[b, 4, col], jac[b, 5, col] = ax, ay, az
            q0, q1, q2, q3 = _normalize(q0, q1, q2, q3)
            _mat(q0, q1, q2, q3, m)
        sx, sy, sz = site_f[POS], site_f[POS + 1], site_f[POS + 2]
        pos[b, 0] = m[0, 0] * sx + m[0, 1] * sy + m[0, 2] * sz + px
        pos[b, 1] = m[1, 0] * sx + m[1, 1] * sy + m[1, 2] * sz + py
        pos[b, 2] = m[2, 0] * sx + m[2, 1] * sy + m[2, 2] * sz + pz
        s0, s1, s2, s3 = _mul(
            q0, q1, q2, q3, site_f[QUAT], site_f[QUAT + 1], site_f[QUAT + 2], site_f[QUAT + 3]
        )
        quat[b, 0], quat[b, 1], quat[b, 2], quat[b, 3] = s0, s1, s2, s3
        _mat(s0, s1, s2, s3, xmat[b])
        for j in range(jnt_i.shape[0]):
            col = jnt_i[j, JNT_COL]
            if col < 0:
                continue
            ax, ay, az = jac[b, 3, col], jac[b, 4, col], jac[b, 5, col]
            if jnt_i[j, JNT_TYPE] == SLIDE:
                jac[b, 0, col], jac[b, 1, col], jac[b, 2, col] = ax, ay, az
                jac[b, 3, col], jac[b, 4, col], jac[b, 5, col] = 0.0, 0.0, 0.0
            else:  # mju_cross(xaxis, site_xpos - xanchor)
                rx = pos[b, 0] - jac[b, 0, col]
                ry = pos[b, 1] - jac[b, 1, col]
                rz = pos[b, 2] - jac[b, 2, col]
                jac[b, 0, col] = ay * rz - az * ry
                jac[b, 1, col] = az * rx - ax * rz
                jac[b, 2, col] = ax * ry - ay * rx


@numba.njit(cache=True)
def joint_jacobian(xaxis, xanchor, site_xpos, site, joints, slide):
    """The kernel of ``point_jacobian``: (B, njnt, 3), (B, njnt, 3), (B, nsite, 3) → (B, 3, n)."""
    n_runs, n = xaxis.shape[0], joints.shape[0]
    jac = np.empty((n_runs, 3, n))
    for b in range(n_runs):
        px, py, pz = site_xpos[b, site, 0], site_xpos[b, site, 1], site_xpos[b, site, 2]
        for i in range(n):
            j = joints[i]
            ax, ay, az = xaxis[b, j, 0], xaxis[b, j, 1], xaxis[b, j, 2]
            if slide[i]:
                jac[b, 0, i], jac[b, 1, i], jac[b, 2, i] = ax, ay, az
                continue
            rx, ry, rz = px - xanchor[b, j, 0], py - xanchor[b, j, 1], pz - xanchor[b, j, 2]
            jac[b, 0, i] = ay * rz - az * ry
            jac[b, 1, i] = az * rx - ax * rz
            jac[b, 2, i] = ax * ry - ay * rx
    return jac
