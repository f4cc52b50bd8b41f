"""A trained policy's checkpoint: the greedy policy as a plain multilayer perceptron (numpy only).

``policy.npz`` holds the layers W_i (out, in), b_i (out,); ``policy.json`` what the policy was
trained on (``observe``, ``history``, ``action_scale``, ``env``, ``rate``, ``algo``, ``seed``,
``total_steps``). The greedy action is a = clip(mu(obs), -1, 1) with
mu = W_L tanh(... tanh(W_1 obs + b_1) ...) + b_L (then tanh(mu) with ``output: tanh``), and the
force f = action_scale a. Loading needs no RL library: ``outer=policy`` runs a trained policy in
the app from these two files.
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from admittance_bench.errors import ConfigError, invalid
from admittance_bench.rl.observation import OBSERVE, observation_size

WEIGHTS, META = "policy.npz", "policy.json"
META_KEYS = ("observe", "history", "action_scale")


@dataclass(frozen=True)
class MlpPolicy:
    """The greedy policy: tanh hidden layers, a linear output (one action)."""

    weights: tuple[np.ndarray, ...]
    biases: tuple[np.ndarray, ...]
    meta: dict[str, Any] = field(default_factory=dict)

    def mean(self, obs: np.ndarray) -> np.ndarray:
        """mu(obs) before the clip: obs (N, d) -> (N, 1)."""
        h = np.asarray(obs, dtype=float)
        for W, b in zip(self.weights[:-1], self.biases[:-1], strict=True):
            h = np.tanh(h @ W.T + b)
        out = h @ self.weights[-1].T + self.biases[-1]
        return np.tanh(out) if self.squashed else out

    @property
    def squashed(self) -> bool:
        """Whether the output layer is followed by tanh (``output: tanh`` in policy.json)."""
        return self.meta.get("output", "linear") == "tanh"

    def action(self, obs: np.ndarray) -> np.ndarray:
        """The greedy action clip(mu(obs), -1, 1): obs (N, d) -> (N, 1)."""
        return np.clip(self.mean(obs), -1.0, 1.0)

    def jacobian(self, obs: np.ndarray) -> np.ndarray:
        """d a / d obs of the greedy action (0 where the clip is active): (N, d) -> (N, 1, d)."""
        h = np.asarray(obs, dtype=float)
        J = np.broadcast_to(np.eye(h.shape[1]), (h.shape[0], h.shape[1], h.shape[1]))
        for W, b in zip(self.weights[:-1], self.biases[:-1], strict=True):
            h = np.tanh(h @ W.T + b)
            J = (1.0 - h**2)[:, :, None] * np.einsum("ij,njk->nik", W, J)
        J = np.einsum("ij,njk->nik", self.weights[-1], J)
        out = h @ self.weights[-1].T + self.biases[-1]  # (N, 1)
        if self.squashed:
            return (1.0 - np.tanh(out) ** 2)[:, :, None] * J
        return np.where((np.abs(out) < 1.0)[:, :, None], J, 0.0)


def save(run_dir: Path, policy: MlpPolicy) -> None:
    """Write ``policy.npz`` and ``policy.json`` into ``run_dir``."""
    arrays: dict[str, Any] = {f"W{i}": W for i, W in enumerate(policy.weights)}
    arrays |= {f"b{i}": b for i, b in enumerate(policy.biases)}
    tmp = run_dir / (WEIGHTS + ".tmp.npz")
    np.savez(tmp, **arrays)
    tmp.replace(run_dir / WEIGHTS)
    text = run_dir / (META + ".tmp")
    text.write_text(json.dumps(policy.meta, indent=2, sort_keys=True) + "\n", encoding="utf-8")
    text.replace(run_dir / META)


def load(run_dir: str | Path, key: str = "outer.checkpoint") -> MlpPolicy:
    """The policy saved in ``run_dir``; a ``ConfigError`` naming ``key`` if there is none or it
    does not fit the observation it says it was trained on."""
    folder = Path(str(run_dir))
    allowed = "the run folder of an experiment=train_rl run (policy.npz, policy.json)"
    if not str(run_dir) or not (folder / WEIGHTS).is_file() or not (folder / META).is_file():
        raise invalid(key, str(run_dir), allowed, "no policy.npz and policy.json there")
    try:
        meta = json.loads((folder / META).read_text(encoding="utf-8"))
        with np.load(folder / WEIGHTS) as data:
            n = len([k for k in data.files if k.startswith("W")])
            weights = tuple(np.asarray(data[f"W{i}"], dtype=float) for i in range(n))
            biases = tuple(np.asarray(data[f"b{i}"], dtype=float) for i in range(n))
    except (OSError, ValueError, KeyError) as err:
        raise invalid(key, str(run_dir), allowed, f"unreadable: {err}") from None
    if not isinstance(meta, dict) or any(k not in meta for k in META_KEYS):
        raise invalid(key, str(run_dir), allowed, f"policy.json lacks one of {META_KEYS}")
    if meta["observe"] not in OBSERVE:
        raise invalid(key, str(run_dir), allowed, f"observe={meta['observe']!r} is unknown")
    if meta.get("task", "admittance") != "admittance":
        raise invalid(key, str(run_dir), allowed, f"trained with rl.task={meta['task']!r}: "
                      "its policy reads that task's observation, not chi")  # fmt: skip
    size = observation_size(str(meta["observe"]), int(meta["history"]))
    shapes_ok = n >= 1 and weights[0].ndim == 2 and weights[-1].shape[0] == 1
    for i in range(1, n):
        shapes_ok &= weights[i].ndim == 2 and weights[i].shape[1] == weights[i - 1].shape[0]
    shapes_ok &= all(b.shape == (W.shape[0],) for W, b in zip(weights, biases, strict=True))
    if not shapes_ok or weights[0].shape[1] != size:
        raise ConfigError(
            f"{key}={str(run_dir)!r} is invalid: its policy takes observations of "
            f"{weights[0].shape[1] if n else 0} values, and observe={meta['observe']!r} with "
            f"history={meta['history']} gives {size}; allowed is a checkpoint of that "
            "observation space"
        )
    return MlpPolicy(weights, biases, meta)
