"""Model-based LQR baseline of the outer loop, reading the true environment (A_e(k), B_e(k)).

``mode="recursion"`` (default, what the paper compares against): the time-varying gain (25) along
the Riccati recursion (27) from P(0) = 0, advanced one step per sample k with the model of that
sample, so the gains equal ``riccati_recursion`` on the same sequence (bit for bit).
``mode="dare"``: the frozen-time DARE (26) of the model at k (re-solved only when it changes).
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np

from admittance_bench.control.admittance import EnvModel, augmented_model, augmented_weights
from admittance_bench.control.lqr import riccati_step, solve_dare_batched
from admittance_bench.control.outer.base import GainController
from admittance_bench.control.outer.common import weights
from admittance_bench.control.outer.seeding import Seed, run_seeds
from admittance_bench.control.ranges import arguments
from admittance_bench.errors import invalid

SystemModel = Callable[[int], tuple[np.ndarray, np.ndarray]]
"""k -> (A(k) (B, n, n), B(k) (B, n, m)), leading axis broadcastable to the batch."""


class LQRController(GainController):
    """LQR admittance f = iota_k chi (58) with iota_k from the true model; no exploration.

    Args:
        env_model: k -> (A_e(k), B_e(k)) broadcastable to (B,); augmented with G by (55)-(56).
        S, R, G: weights of (53) and the desired-trajectory gain (54).
        system_model: instead of env_model, a generic k -> (A (B, n, n), B (B, n, m)).
        state_weight: (n, n) state weight for a generic system (default S_bar of (57)).
        mode: "recursion" (27) or "dare" (26).
    """

    # the settings ``check_parameters`` derives from the constructor's parameters
    model: SystemModel
    Q: np.ndarray
    R: np.ndarray
    n: int
    m: int
    mode: str

    def __init__(
        self,
        env_model: EnvModel | None = None,
        S: float = 1.0,
        R: float | np.ndarray = 1.0,
        G: float = 0.98,
        *,
        system_model: SystemModel | None = None,
        state_weight: np.ndarray | None = None,
        mode: str = "recursion",
    ):
        self._configure(locals())

    @classmethod
    def check_parameters(cls, **params: Any) -> dict[str, Any]:
        """The constructor's settings (``model``, ``Q``, ``R``, their sizes ``n``, ``m``,
        ``mode``), or the ``ConfigError`` of the first bad parameter; the check before a run calls
        it without building the controller (the model is wrapped by (55)-(56), not evaluated: the
        run evaluates it)."""
        p = arguments(cls, params)
        env_model, system_model, mode = p["env_model"], p["system_model"], p["mode"]
        if system_model is not None and not callable(system_model):
            allowed = "a function k -> (A, B), passed from Python, not a config value"
            raise invalid("outer.system_model", system_model, allowed)
        if (env_model is None) == (system_model is None):
            given = "a function" if system_model is not None else None
            raise invalid("outer.system_model", given,
                          "exactly one of the environment's model and system_model")  # fmt: skip
        if mode not in ("recursion", "dare"):
            raise invalid("outer.mode", mode, "recursion or dare")
        if system_model is not None:
            model: SystemModel = system_model
        else:
            assert env_model is not None
            model = augmented_model(env_model, p["G"])
        Q, R_ = weights(p["S"], p["R"], p["state_weight"], augmented_weights)
        return {"model": model, "Q": Q, "R": R_, "n": Q.shape[0], "m": R_.shape[0], "mode": mode}

    def _system(self, k: int) -> tuple[np.ndarray, np.ndarray]:
        A, B = self.model(k)
        Bn, n, m = self.n_runs, self.Q.shape[0], self.R.shape[0]
        # Contiguous copies: strided or broadcast views round differently for B > 1 than B = 1.
        return (
            np.ascontiguousarray(np.broadcast_to(np.asarray(A, float), (Bn, n, n))),
            np.ascontiguousarray(np.broadcast_to(np.asarray(B, float), (Bn, n, m))),
        )

    def reset(self, n_runs: int, seed: Seed) -> None:
        run_seeds(seed, n_runs)  # validates; the LQR draws no random numbers
        self.n_runs = n_runs
        self._k = 0
        self._P = np.zeros((n_runs, self.Q.shape[0], self.Q.shape[0]))  # P_k, P(0) = 0
        self._step: tuple[np.ndarray, np.ndarray] | None = None  # (K_k, P_{k+1})
        self._dare: tuple[np.ndarray, np.ndarray, np.ndarray] | None = None  # (A, B, K)
        self._gain: np.ndarray | None = None

    def admittance_gain(self, k: int) -> np.ndarray:
        if self.mode == "dare":
            A, B = self._system(k)
            if self._dare is None or not (
                np.array_equal(self._dare[0], A) and np.array_equal(self._dare[1], B)
            ):
                self._dare = (A.copy(), B.copy(), solve_dare_batched(A, B, self.Q, self.R)[0])
            self._gain = self._dare[2]
            return self._gain.copy()
        if k < self._k:
            raise invalid("k", k, f"a sample k >= the current k = {self._k}")
        while True:
            if self._step is None:
                self._step = riccati_step(*self._system(self._k), self.Q, self.R, self._P)
            if self._k == k:
                self._gain = self._step[0]
                return self._gain.copy()
            self._P, self._step = self._step[1], None
            self._k += 1

    def _acting_gain(self, k: int) -> np.ndarray:
        return self.admittance_gain(k)

    def diagnostics(self) -> dict[str, Any]:
        gain = None if self._gain is None else self._gain.reshape(self.n_runs, -1).tolist()
        return {"mode": self.mode, "gain_final": gain}
