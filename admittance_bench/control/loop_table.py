"""The compiled physics pass's arrays handed over as one table of addresses.

The compiled physics pass (``loop_kernels``' notes) reads about ninety arrays. Passed as arrays,
numba converts each at every call (≈ 0.15 µs apiece: about as long as the pass's own arithmetic at
B = 1). ``Table`` instead keeps, for each array, its address, shape and strides in one int64
array, rewritten only for the arrays that were replaced since the last call; the compiled side
(``shared_table_pass``, ``joint_table_pass``) rebuilds the arrays from it (no copy: views of the
same memory) and runs the pass. The table keeps every array it lists alive.

Each slot has a fixed kind (dtype and dimensions: ``SLOTS``). Every array must be C-contiguous
except the physics' ``qpos`` and ``qvel`` (a ``mujoco.batch`` row stride); an array that does not
fit its slot makes ``Table.set`` return False (the caller takes the Python path instead).
"""

from __future__ import annotations

from collections.abc import Sequence

import numba
import numpy as np
from numba import types
from numba.core import cgutils
from numba.extending import intrinsic

from admittance_bench.control import loop_kernels as lk
from admittance_bench.control import rbf_kernels as rk

WIDTH = 8  # table entries per slot: address, shape (3), strides in bytes (3), unused
HEADER = 8  # leading entries: the contact sensor's address, the hand site, a zero (``ZERO``)
ZERO = 2

# every slot: its dtype and dimensions ("s": a float64 2-D array with a row stride), in order
F1, F2, F3, I1, I2, B1, B2, S2 = "f1", "f2", "f3", "i1", "i2", "b1", "b2", "s2"
SLOTS = (
    # ref: x_r, smooth_x, smooth_v, x_f, v_f, p0, x0, u, offset, v_path, p_r, dx, quat
    F1, F1, F1, F1, F1, F2, F1, F2, F2, F2, F2, F2, F2,
    # clik: hold, q_r, q̇_r, q̈_r; the chain's arrays (active_adr, body_f, body_j, jnt_f, jnt_i,
    # site_f) and outputs (pos, xmat, quat, jac); gain, weight, lower, upper, err, jw, v, cols
    F2, F2, F2, F2, I1, F2, I1, F2, I2, F1, F2, F3, F2, F3, F1, F1, F1, F1, F2, F3, F2, I1,
    # sim: qpos, qvel, qfrc_bias, sensordata, site_xpos, xaxis, xanchor, jnt_ids, slide,
    # qpos_adr, dof_adr
    S2, S2, F2, F2, F3, F3, F3, I1, B1, I1, I1,
    # arm: q, q̇, q_r, q̇_r, q̈_r, τ_e
    F2, F2, F2, F2, F2, F2,
    # force: F_n, F_t, F_e, measured, p_s, sums, held_contact, push_N
    F2, F2, F2, F2, F2, F2, B1, F1,
    # law: gains, nn_joints, bounds (2-D shared, 3-D per joint: ``BOUNDS``)
    F2, I1, F2,
    # net: centres, widths, active, weights
    F3, F2, B2, F3,
    # out: τ, e_v, u, f_hat, s, d2, e_net, f_net
    F2, F2, F2, F2, F2, F2, F2, F2,
    # adapt: window, counters, rule
    F3, I2, F1,
    # holds: left q_hold, kp, kd, qpos_adr, dof_adr, actuator; right q_hold, kp, kd, qpos_adr,
    # dof_adr, held; ctrl, τ
    F1, F1, F1, I1, I1, I1, F1, F1, F1, I1, I1, I1, F2, F2,
)  # fmt: skip
BOUNDS = 62  # the slot of the law's bounds
N_SLOTS = len(SLOTS)
assert N_SLOTS == 92
_DTYPES = {"f": np.dtype(np.float64), "s": np.dtype(np.float64), "i": np.dtype(np.int64),
           "b": np.dtype(np.bool_)}  # fmt: skip


class Table:
    """The addresses, shapes and strides of the pass's arrays (module doc)."""

    def __init__(self, per_joint: bool) -> None:
        self.kinds = list(SLOTS)
        if per_joint:
            self.kinds[BOUNDS] = F3
        self.table = np.zeros(HEADER + WIDTH * N_SLOTS, dtype=np.int64)
        self.arrays: list[np.ndarray | None] = [None] * N_SLOTS  # kept alive

    def set(self, arrays: Sequence[np.ndarray], contact_adr: int, site: int) -> bool:
        """List ``arrays`` (one per slot, in ``SLOTS`` order); False if one does not fit."""
        t = self.table
        t[0], t[1] = contact_adr, site
        held = self.arrays
        for k, x in enumerate(arrays):
            if x is held[k]:
                continue
            kind = self.kinds[k]
            if x.dtype != _DTYPES[kind[0]] or x.ndim != int(kind[1]):
                return False
            if kind[0] != "s" and not x.flags.c_contiguous:
                return False
            o = HEADER + WIDTH * k
            t[o] = x.ctypes.data
            t[o + 1 : o + 1 + x.ndim] = x.shape
            t[o + 4 : o + 4 + x.ndim] = x.strides
            held[k] = x
        return True


@intrinsic
def _pointer(typingctx, address):
    """The int64 ``address`` as a void pointer (for ``numba.carray``)."""

    def codegen(context, builder, signature, args):
        return builder.inttoptr(args[0], cgutils.voidptr_t)

    return types.voidptr(types.int64), codegen


@numba.njit(cache=True)
def _f1(t, k):
    o = HEADER + WIDTH * k
    return numba.carray(_pointer(t[o]), (t[o + 1],), np.float64)


@numba.njit(cache=True)
def _f2(t, k):
    o = HEADER + WIDTH * k
    return numba.carray(_pointer(t[o]), (t[o + 1], t[o + 2]), np.float64)


@numba.njit(cache=True)
def _f3(t, k):
    o = HEADER + WIDTH * k
    return numba.carray(_pointer(t[o]), (t[o + 1], t[o + 2], t[o + 3]), np.float64)


@numba.njit(cache=True)
def _i1(t, k):
    o = HEADER + WIDTH * k
    return numba.carray(_pointer(t[o]), (t[o + 1],), np.int64)


@numba.njit(cache=True)
def _i2(t, k):
    o = HEADER + WIDTH * k
    return numba.carray(_pointer(t[o]), (t[o + 1], t[o + 2]), np.int64)


@numba.njit(cache=True)
def _b1(t, k):
    o = HEADER + WIDTH * k
    return numba.carray(_pointer(t[o]), (t[o + 1],), np.bool_)


@numba.njit(cache=True)
def _b2(t, k):
    o = HEADER + WIDTH * k
    return numba.carray(_pointer(t[o]), (t[o + 1], t[o + 2]), np.bool_)


@numba.njit(cache=True)
def _s2(t, k):
    o = HEADER + WIDTH * k
    base = numba.carray(_pointer(t[o]), (1,), np.float64)
    return np.lib.stride_tricks.as_strided(base, (t[o + 1], t[o + 2]), (t[o + 4], t[o + 5]))


@numba.njit(cache=True)
def _groups(t):
    """Every group of the pass but the law (``loop_kernels``' notes), from the table."""
    z = t[ZERO]  # 0, read at run time: slot numbers z + k are not literals (numba would compile
    # each helper once per literal slot number)
    ref = (
        _f1(t, z + 0), _f1(t, z + 1), _f1(t, z + 2), _f1(t, z + 3), _f1(t, z + 4),
        _f2(t, z + 5), _f1(t, z + 6), _f2(t, z + 7), _f2(t, z + 8), _f2(t, z + 9),
        _f2(t, z + 10), _f2(t, z + 11), _f2(t, z + 12),
    )  # fmt: skip
    arrays = (
        _i1(t, z + 17), _f2(t, z + 18), _i1(t, z + 19), _f2(t, z + 20), _i2(t, z + 21),
        _f1(t, z + 22),
    )  # fmt: skip
    chain_out = (_f2(t, z + 23), _f3(t, z + 24), _f2(t, z + 25), _f3(t, z + 26))
    clik = (
        _f2(t, z + 13), _f2(t, z + 14), _f2(t, z + 15), _f2(t, z + 16), arrays, chain_out,
        _f1(t, z + 27), _f1(t, z + 28), _f1(t, z + 29), _f1(t, z + 30), _f2(t, z + 31),
        _f3(t, z + 32), _f2(t, z + 33), _i1(t, z + 34),
    )  # fmt: skip
    sim = (
        _s2(t, z + 35), _s2(t, z + 36), _f2(t, z + 37), _f2(t, z + 38), _f3(t, z + 39),
        _f3(t, z + 40), _f3(t, z + 41), _i1(t, z + 42), _b1(t, z + 43), _i1(t, z + 44),
        _i1(t, z + 45),
    )  # fmt: skip
    where = (t[0], t[1])
    arm = (
        _f2(t, z + 46), _f2(t, z + 47), _f2(t, z + 48), _f2(t, z + 49), _f2(t, z + 50),
        _f2(t, z + 51),
    )  # fmt: skip
    force = (
        _f2(t, z + 52), _f2(t, z + 53), _f2(t, z + 54), _f2(t, z + 55), _f2(t, z + 56),
        _f2(t, z + 57), _b1(t, z + 58), _f1(t, z + 59),
    )  # fmt: skip
    net = (_f3(t, z + 63), _f2(t, z + 64), _b2(t, z + 65), _f3(t, z + 66))
    out = (
        _f2(t, z + 67), _f2(t, z + 68), _f2(t, z + 69), _f2(t, z + 70), _f2(t, z + 71),
        _f2(t, z + 72), _f2(t, z + 73), _f2(t, z + 74),
    )  # fmt: skip
    adapt = (_f3(t, z + 75), _i2(t, z + 76), _f1(t, z + 77))
    holds = (
        _f1(t, z + 78), _f1(t, z + 79), _f1(t, z + 80), _i1(t, z + 81), _i1(t, z + 82),
        _i1(t, z + 83), _f1(t, z + 84), _f1(t, z + 85), _f1(t, z + 86), _i1(t, z + 87),
        _i1(t, z + 88), _i1(t, z + 89), _f2(t, z + 90), _f2(t, z + 91),
    )  # fmt: skip
    return ref, clik, sim, where, arm, force, net, out, adapt, holds


@numba.njit(cache=True)
def shared_table_pass(t, flags, step):
    """One physics step (the shared network) on the arrays of table ``t`` (``Table.table``);
    -1, or the first row whose DLS matrix is singular (then nothing after CLIK's rate ran)."""
    ref, clik, sim, where, arm, force, net, out, adapt, holds = _groups(t)
    z = t[ZERO]
    singular = lk._reference(flags, step, ref, clik, sim, where, arm, force)
    if singular >= 0:
        return singular
    law = (_f2(t, z + 60), _i1(t, z + 61), _f2(t, z + 62))
    rk.torque_step(arm, law, net, step[lk.LAW_STEP], step[lk.LAW_DECAY], out[:6])
    if flags[lk.ADAPT]:
        window, counters, rule = adapt
        rk.adapt(out[2], out[4], out[5], step[lk.DT], net, window, counters, rule)
    lk._holds(flags, sim, arm, holds)
    return -1


@numba.njit(cache=True)
def joint_table_pass(t, flags, step):
    """``shared_table_pass`` with one network per joint (``rbf_kernels.joint_adapt_step`` or
    ``joint_torque_step``)."""
    ref, clik, sim, where, arm, force, net, out, adapt, holds = _groups(t)
    z = t[ZERO]
    singular = lk._reference(flags, step, ref, clik, sim, where, arm, force)
    if singular >= 0:
        return singular
    law = (_f2(t, z + 60), _i1(t, z + 61), _f3(t, z + 62))
    law_step, decay = step[lk.LAW_STEP], step[lk.LAW_DECAY]
    if flags[lk.ADAPT]:
        window, counters, rule = adapt
        rk.joint_adapt_step(arm, law, net, law_step, decay, out, step[lk.DT], window, counters,
                            rule)  # fmt: skip
    else:
        rk.joint_torque_step(arm, law, net, law_step, decay, out)
    lk._holds(flags, sim, arm, holds)
    return -1
