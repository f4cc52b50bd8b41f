"""A trained policy (``experiment=train_rl``) as the outer controller: f = action_scale pi(obs).

The policy's observation is built as ``Admittance-v0`` builds it: chi = [x; x_d] and, per its
``observe``, the phase (sin, cos) of eq. (76)'s angle 0.05 rate k at the rate it was trained on
(k the loop's sample index), or the last ``history`` (x, f) it acted on. Its admittance gain
iota_k is the Jacobian d f / d chi of the greedy policy at the last state it saw (the state it
acted on; before acting at k, the end chi_k of the transition it was given), so that
``gain_rel_error_*`` and ``gain_sign_agreement`` compare it with the LQR gain as for every
learner; for a linear policy it is the policy's own matrix. It learns nothing, draws nothing.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from admittance_bench.control.outer.base import OuterBase
from admittance_bench.control.outer.seeding import Seed, run_seeds
from admittance_bench.control.ranges import arguments
from admittance_bench.rl import checkpoint as ckpt
from admittance_bench.rl.observation import phase_angle


class PolicyController(OuterBase):
    """Args: checkpoint: the run folder of an ``experiment=train_rl`` run (policy.npz/json)."""

    policy: ckpt.MlpPolicy
    observe: str
    history: int
    scale: float
    rate: float
    n: int
    m: int

    def __init__(self, checkpoint: str = ""):
        vars(self).update(self.check_parameters(checkpoint=checkpoint))
        self.n_runs = 0

    @classmethod
    def check_parameters(cls, **params: Any) -> dict[str, Any]:
        """The constructor's settings from its checkpoint, or the ``ConfigError`` naming
        ``outer.checkpoint``. The check is the loading: the two small files are read and the
        policy's layers checked against the observation it was trained on (no controller is
        built; the run reads the files again)."""
        return cls._settings(ckpt.load(arguments(cls, params)["checkpoint"]))

    @classmethod
    def from_policy(cls, policy: ckpt.MlpPolicy) -> PolicyController:
        """The controller of a policy in memory (its ``meta`` as ``policy.json`` holds)."""
        ctrl = cls.__new__(cls)
        vars(ctrl).update(cls._settings(policy))
        ctrl.n_runs = 0
        return ctrl

    @staticmethod
    def _settings(policy: ckpt.MlpPolicy) -> dict[str, Any]:
        meta = policy.meta
        return {
            "policy": policy, "observe": str(meta["observe"]), "history": int(meta["history"]),
            "scale": float(meta["action_scale"]), "rate": float(meta.get("rate", 1.0)),
            "n": 2, "m": 1,  # it acts on chi = [x; x_d] with one force
        }  # fmt: skip

    def reset(self, n_runs: int, seed: Seed) -> None:
        run_seeds(seed, n_runs)  # validates; no random numbers
        self.n_runs = n_runs
        self._past = np.zeros((n_runs, self.history, 2))  # (x, f) of the last samples acted on
        self._chi = np.zeros((n_runs, 2))
        self._k = 0

    def _obs(self, chi: np.ndarray, k: int) -> np.ndarray:
        parts = [chi]
        if self.observe == "phase":
            theta = float(phase_angle(self.rate, k))
            parts.append(np.tile([np.sin(theta), np.cos(theta)], (chi.shape[0], 1)))
        elif self.observe == "transitions":
            parts.append(self._past.reshape(chi.shape[0], -1))
        return np.concatenate(parts, axis=1)

    def admittance_gain(self, k: int) -> np.ndarray:
        J = self.policy.jacobian(self._obs(self._chi, k))  # (B, 1, d)
        return self.scale * J[:, :, :2]

    def act(self, chi: np.ndarray, k: int) -> np.ndarray:
        chi = np.asarray(chi, dtype=float)
        f = self.scale * self.policy.action(self._obs(chi, k))  # (B, 1)
        self._chi, self._k = chi.copy(), k
        self._past = np.concatenate([np.stack([chi[:, 0], f[:, 0]], 1)[:, None], self._past], 1)
        self._past = self._past[:, : self.history]
        return f

    def _reached(self, chi_next: np.ndarray) -> None:
        """Nothing to learn: remembers chi_next, where the next gain is taken."""
        self._chi = np.asarray(chi_next, dtype=float).copy()

    def diagnostics(self) -> dict[str, Any]:
        return {key: self.policy.meta.get(key) for key in
                ("algo", "observe", "history", "rate", "seed", "total_steps")}  # fmt: skip
