"""A named subset of a model's joints: their qpos/dof addresses and ranges.

CLIK and the model-based inner controllers work on the n active joints of one arm; every other
joint of the model is held at a configuration the caller gives (``hold``).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import mujoco
import numpy as np

from admittance_bench.errors import invalid

_ONE_DOF = (int(mujoco.mjtJoint.mjJNT_HINGE), int(mujoco.mjtJoint.mjJNT_SLIDE))


@dataclass(frozen=True)
class JointSelection:
    """The active joints, by name, in the order given."""

    names: tuple[str, ...]
    qpos_adr: np.ndarray  # (n,) int: indices into qpos
    dof_adr: np.ndarray  # (n,) int: indices into qvel / qfrc_*
    limited: np.ndarray  # (n,) bool
    lower: np.ndarray  # (n,) [rad or m], -inf where not limited
    upper: np.ndarray  # (n,) [rad or m], +inf where not limited

    @property
    def n(self) -> int:
        return len(self.names)


def select_joints(model: mujoco.MjModel, names: Sequence[str]) -> JointSelection:
    """Look up 1-dof joints by name; ConfigError for unknown, repeated or multi-dof joints."""
    names = tuple(names)
    if not names:
        raise invalid("joints", (), "at least one joint name")
    if len(set(names)) != len(names):
        raise invalid("joints", list(names), "unique names")
    qpos_adr, dof_adr, limited, lower, upper = [], [], [], [], []
    for name in names:
        jid = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, name)
        if jid < 0:
            known = [model.joint(i).name for i in range(model.njnt)]
            raise invalid(
                "joints", list(names), f"joints of the model {known}", f"{name!r} is not one"
            )
        if int(model.jnt_type[jid]) not in _ONE_DOF:
            raise invalid("joints", list(names), "hinge or slide joints", f"{name!r} is neither")
        qpos_adr.append(model.jnt_qposadr[jid])
        dof_adr.append(model.jnt_dofadr[jid])
        is_limited = bool(model.jnt_limited[jid])
        limited.append(is_limited)
        lower.append(model.jnt_range[jid, 0] if is_limited else -np.inf)
        upper.append(model.jnt_range[jid, 1] if is_limited else np.inf)
    return JointSelection(
        names=names,
        qpos_adr=np.asarray(qpos_adr, dtype=int),
        dof_adr=np.asarray(dof_adr, dtype=int),
        limited=np.asarray(limited, dtype=bool),
        lower=np.asarray(lower, dtype=float),
        upper=np.asarray(upper, dtype=float),
    )


def hold_configuration(model: mujoco.MjModel, hold: np.ndarray | None, n_runs: int) -> np.ndarray:
    """Full qpos per run for the joints not controlled: ``hold`` (nq,) or (B, nq), else qpos0.

    Returns (B, nq).
    """
    if hold is None:
        return np.tile(model.qpos0, (n_runs, 1))
    hold = np.asarray(hold, dtype=float)
    if hold.shape == (model.nq,):
        return np.tile(hold, (n_runs, 1))
    if hold.shape == (n_runs, model.nq):
        return hold.copy()
    raise invalid("hold.shape", hold.shape, f"({model.nq},) or ({n_runs}, {model.nq})")
