"""When a run has diverged although every number stays finite: the bounds of the ``bounds`` group.

``Monitor`` checks every row (run) at every outer sample against the force, position, running
cost, gain and (in MuJoCo) amplification bounds; ``derive`` fills the bounds left null from the
LQR's own episode on model (4)."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from admittance_bench.control.admittance import greedy_rollout


@dataclass(frozen=True)
class Bounds:
    """The bounds of one part, in its loop's units (``key``: the config key each comes from)."""

    force_N: float  # |f| [N] (model (4): its normalized force)
    position: float  # |x| (model (4): normalized; MuJoCo: [m])
    cost: float  # running cost (57)
    gain: float  # largest |iota| entry
    position_key: str = "bounds.position"
    amplification: float = math.inf  # |prod (a_k + b_k iota_x,k)| since x_d's last restart


def nominal_desired(samples: int, G: float, xd0: float, restart_every: int) -> np.ndarray:
    """x_d(k) = G^k x_d(0), restarting at x_d(0) every ``restart_every`` > 0 samples. (K,)"""
    k = np.arange(samples)
    since = k % restart_every if restart_every > 0 else k
    return xd0 * np.power(G, since.astype(float))


def derive(
    node: Any, A_e: np.ndarray, B_e: np.ndarray, gain_lqr: np.ndarray, x_d: np.ndarray,
    S: float, R: float, x0: float, restart_every: int, force_scale: float = 1.0,
    workspace: bool = False,
) -> Bounds:  # fmt: skip
    """The bounds of the ``bounds`` config ``node``, each null one derived from the LQR's
    episode on model (4) (A_e, B_e (K,), its gains (K, 2)) from x0 along x_d (K,): the run's
    realization on model (4), the nominal one (``nominal_desired``) in MuJoCo.

    Floors keep a derived bound positive where the LQR does nothing (S = 0): the force
    |x_d(0)|, the position max(|x0|, |x_d(0)|), the gain 1, the cost R f² + S x² per restart of
    these. The amplification is factor² times the LQR's own (at least 1): a deviation of
    1/factor of the task's scale grown beyond the position bound. ``force_scale`` turns the
    model's force into the loop's [N]; ``workspace``: MuJoCo's position bound is ``workspace_m``
    [m]."""
    factor = float(node.factor)
    samples = len(A_e)
    xd0 = float(x_d[0])
    x, f = greedy_rollout(A_e, B_e, x_d, gain_lqr, x0)
    f_ref = max(float(np.abs(f).max(initial=0.0)), abs(xd0))
    x_ref = max(abs(x0), abs(xd0), float(np.abs(x).max(initial=0.0)))
    cost_lqr = float(np.sum(S * (x - x_d) ** 2 + R * f**2))
    restarts = math.ceil(samples / restart_every) if restart_every > 0 else 1
    cost_ref = max(cost_lqr, restarts * (R * f_ref**2 + S * x_ref**2))
    gain_ref = max(1.0, float(np.abs(gain_lqr).max(initial=0.0)))

    def pick(key: str, derived: float) -> float:
        value = node.get(key)
        return derived if value is None else float(value)

    if workspace:
        position, position_key = float(node.workspace_m), "bounds.workspace_m"
    else:
        position, position_key = pick("position", factor * x_ref), "bounds.position"
    return Bounds(
        force_N=pick("force_N", factor * f_ref * force_scale),
        position=position,
        cost=pick("cost", factor**2 * cost_ref),
        gain=pick("gain", factor * gain_ref),
        position_key=position_key,
        amplification=pick(
            "amplification", factor**2 * amplification(A_e, B_e, gain_lqr[:, 0], restart_every)
        ),
    )


def amplification(
    A_e: np.ndarray, B_e: np.ndarray, gain_x: np.ndarray, restart_every: int
) -> float:
    """The largest |prod_j (a_j + b_j iota_x,j)| over the samples since x_d last restarted
    (at least 1), of gains iota_x (K,) along A_e, B_e (K,)."""
    with np.errstate(divide="ignore", invalid="ignore"):
        m = np.log(np.abs(np.asarray(A_e) + np.asarray(B_e) * np.asarray(gain_x)))
    k = np.arange(len(m))
    segment = k // restart_every if restart_every > 0 else np.zeros_like(k)
    total = np.cumsum(m)
    first = np.flatnonzero(np.r_[True, segment[1:] != segment[:-1]])  # each segment's start
    before = (total - m)[first]  # the sum before each segment
    since = total - before[np.searchsorted(first, k, side="right") - 1]
    return math.exp(max(0.0, float(since.max(initial=0.0))))


class AmplificationLog:
    """log |prod_j (a_j + b_j iota_x,j)| of B rows since x_d last restarted (every
    ``restart_every`` > 0 samples; 0: since the start)."""

    def __init__(self, restart_every: int, n: int):
        self.restart_every, self.log = int(restart_every), np.zeros(n)

    def __call__(self, k: int, a: float, b: float, gain_x: np.ndarray) -> np.ndarray:
        """Add sample k's factor (its a_k, b_k; gains (B,)); returns the log (B,)."""
        if k == 0 or (self.restart_every > 0 and k % self.restart_every == 0):
            self.log[:] = 0.0
        with np.errstate(divide="ignore", invalid="ignore"):
            self.log += np.log(np.abs(a + b * gain_x))
        return self.log


def replay_crosses(
    bounds: Bounds, x: np.ndarray, x_d: np.ndarray, f: np.ndarray, S: float, R: float
) -> bool:
    """Whether a replay on model (4) (x, x_d, f (K,), the model's units) crosses ``bounds`` (its
    force, position or cost): the replayed gains do not stabilize the model."""
    cost = float(np.sum(S * (x - x_d) ** 2 + R * f**2))
    return not (
        np.abs(f).max(initial=0.0) <= bounds.force_N
        and np.abs(x).max(initial=0.0) <= bounds.position
        and cost <= bounds.cost
    )


def _crossed(name: str, value: float, bound: float, key: str, unit: str, t: float) -> str:
    text = f"{value:.4g}{unit}" if math.isfinite(value) else "non-finite"
    return f"{name} {text} beyond the bound {bound:.4g}{unit} ({key}) at t={t:.4f} s"


class Monitor:
    """The running checks of B rows: call it once per outer sample with that sample's values.

    Every outer sample, each row (run) is checked against four bounds; the first it crosses ends
    it ``diverged``, its reason naming the quantity, its value, the bound and its key, the time,
    the episode (the stack's row of the part) and the sample:

    - the interaction force, |f| > ``force_N``;
    - the position, |x| > ``position`` on model (4), or the hand farther than ``workspace_m``
      from the surface in MuJoCo;
    - the running cost (57), sum_k S (x_k - x_d,k)^2 + R f_k^2 > ``cost``;
    - the outer gain, max |iota| entry > ``gain``;
    - in MuJoCo, the admittance's amplification: the factor by which the applied gains' closed
      loop on model (4), x_{k+1} = (a_k + b_k iota_x,k) x_k, has grown the outer loop's state
      since x_d last restarted, > ``amplification``. The loop's own x_r is clamped
      (``max_depth_m``) and cannot show it: an unstable gain leaves the hand held while its
      unclamped command grows.

    The fifth, an arm torque held at its motor's limit for ``torque_hold_s``, is checked at every
    physics step by ``env.physics``. A bound left null is derived from the task: ``factor`` times
    the LQR's own episode on model (4) (the gains (27) along the environment's sequence and the
    run's x_d; ``derive``), so a run is stopped only orders of magnitude beyond what the task
    asks for.
    """

    def __init__(
        self, bounds: Bounds | list[Bounds], n: int, S: float, R: float, position_unit: str = ""
    ):
        """``bounds``: one for every row, or one per row."""
        self.rows = bounds if isinstance(bounds, list) else [bounds] * n
        self.S, self.R = float(S), float(R)
        self.unit = position_unit
        self.cost = np.zeros(n)  # the running cost (57) of each row
        self.model: tuple[np.ndarray, np.ndarray] | None = None
        self.growth = AmplificationLog(0, n)

    def amplifying(self, A_e: np.ndarray, B_e: np.ndarray, restart_every: int) -> Monitor:
        """Also check the admittance's amplification on model (4) (A_e, B_e (K,))."""
        self.model = (np.asarray(A_e), np.asarray(B_e))
        self.growth = AmplificationLog(restart_every, len(self.cost))
        return self

    def __call__(
        self, t: np.ndarray, x: np.ndarray, x_d: np.ndarray, f: np.ndarray, force_N: np.ndarray,
        gain: np.ndarray, alive: np.ndarray | None = None, k: int | None = None,
    ) -> list[tuple[int, str]]:  # fmt: skip
        """(row, reason) of every live row that crossed a bound at this sample.

        t [s], x, x_d, f (the cost's force, normalized), force_N [N] (B,); gain (B, 2); k the
        sample (for the amplification, when ``amplifying``)."""
        self.cost += self.S * (x - x_d) ** 2 + self.R * f**2
        g = np.abs(gain).max(axis=1)
        if self.model is not None and k is not None:
            A_e, B_e = self.model
            grown = np.exp(self.growth(k, float(A_e[k]), float(B_e[k]), gain[:, 0]))
        else:
            grown = np.zeros(len(x))
        out: list[tuple[int, str]] = []
        rows = np.arange(len(x)) if alive is None else np.flatnonzero(alive)
        for r in rows.tolist():
            b = self.rows[r]
            checks = (
                ("force", abs(force_N[r]), b.force_N, "bounds.force_N", " N"),
                ("position", abs(x[r]), b.position, b.position_key, self.unit),
                ("gain max |iota|", g[r], b.gain, "bounds.gain", ""),
                (
                    "admittance amplification on model (4) since x_d's restart",
                    grown[r],
                    b.amplification,
                    "bounds.amplification",
                    "",
                ),
                ("running cost (57)", self.cost[r], b.cost, "bounds.cost", ""),
            )
            for name, value, bound, key, unit in checks:
                if not value <= bound:  # NaN crosses too
                    out.append((r, _crossed(name, float(value), bound, key, unit, t[r])))
                    break
        return out


def located(reason: str, episode: str, sample: int) -> str:
    """A divergence's reason with the episode (the stack's row of the part, e.g.
    ``full_stack/critic+prbfnn``) and the sample it happened in (negative: while settling).

    The row of a batch is left out on purpose: a run's ``metrics.json`` is the same whether it ran
    alone or in a batch."""
    return f"{reason}; {episode}, " + (f"sample {sample}" if sample >= 0 else "while settling")
