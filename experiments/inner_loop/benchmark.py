"""Time per control step of CLIK and each inner controller, single (B = 1) and batched (B = 64).

Run:  python experiments/inner_loop/benchmark.py [--batch 64] [--seconds 1.0]

On the project's Baxter (baxter_assets/baxter.xml), right arm (7 joints); the networks take
joint right_s1's Z (4-D, 256 lattice nodes, the paper's set-up). The inputs follow the paper's
tracking reference q_d = sin(t/10) on s1 with small tracking errors, so PRBFNN's window
bookkeeping and add rule run as they would in the experiment. Only the controller call is timed
(no physics). Prints a Markdown table: µs per call, and µs per run-step (per call / B).
"""

from __future__ import annotations

import argparse
import functools
import time
from collections.abc import Callable
from typing import Any

import mujoco
import numpy as np

from admittance_bench.assets import assets_dir
from admittance_bench.control.baselines import ComputedTorqueController, PdGravityController
from admittance_bench.control.clik import Clik
from admittance_bench.control.prbfnn import PrbfnnController
from admittance_bench.control.rbfnn import RbfnnController, paper_gains

JOINTS = ("right_s0", "right_s1", "right_e0", "right_e1", "right_w0", "right_w1", "right_w2")
DT = 0.002  # [s] the model's physics step, used as the control period


def _inputs(model: mujoco.MjModel, n_runs: int, k: int) -> tuple[np.ndarray, ...]:
    """(q, q̇, q_r, q̇_r, q̈_r, τ_e) at step k, each (B, 7): s1 on sin(t/10), others at home."""
    home = model.key("home").qpos[:7]
    t = k * DT + 0.01 * np.arange(n_runs)[:, None]
    q_r = np.tile(home, (n_runs, 1))
    dq_r, ddq_r = np.zeros_like(q_r), np.zeros_like(q_r)
    q_r[:, 1:2] = np.sin(t / 10)
    dq_r[:, 1:2] = np.cos(t / 10) / 10
    ddq_r[:, 1:2] = -np.sin(t / 10) / 100
    q = q_r + 0.01 * np.sin(3 * t + np.arange(7))
    return q, dq_r + 0.01, q_r, dq_r, ddq_r, np.zeros_like(q)


def _time_it(step: Callable[[int], object], seconds: float) -> float:
    """Mean wall time of step(k) [µs], over at least `seconds` after a warm-up."""
    for k in range(20):
        step(k)
    n, start, k = 0, time.perf_counter(), 20
    while True:
        for _ in range(50):
            step(k)
            k += 1
        n += 50
        elapsed = time.perf_counter() - start
        if elapsed >= seconds:
            return 1e6 * elapsed / n


def inner_controllers(model: mujoco.MjModel) -> dict[str, Callable[[], Any]]:
    g = paper_gains()
    nets: dict[str, Any] = dict(
        kp=g.kp, kv=g.kv, joints=JOINTS, nn_joints=["right_s1"], nodes_initial=256
    )
    return {
        "rbfnn": lambda: RbfnnController(**nets),
        "prbfnn": lambda: PrbfnnController(**nets, prune_window_s=2.0),
        "pd": lambda: PdGravityController(model, JOINTS),
        "computed_torque": lambda: ComputedTorqueController(model, JOINTS),
    }


def measure(batch: int, seconds: float) -> list[tuple[str, int, float]]:
    """[(controller, B, µs per call)] for B = 1 and B = batch."""
    model = mujoco.MjModel.from_xml_path(str(assets_dir() / "baxter.xml"))
    rows = []
    for n_runs in (1, batch):
        pre = [_inputs(model, n_runs, k) for k in range(200)]
        for name, make in inner_controllers(model).items():
            ctrl = make()
            ctrl.reset(n_runs, 0)
            rows.append((name, n_runs, _time_it(functools.partial(_torque, ctrl, pre), seconds)))
        home = np.tile(model.key("home").qpos[:7], (n_runs, 1))
        for method, gain in (("transpose", 50.0), ("dls", 20.0)):
            clik = Clik(model, JOINTS, gain=gain, method=method)
            clik.reset(home)
            x0 = clik.forward_kinematics(home)[0]
            targets = [x0 + 0.05 * np.sin(0.01 * k) for k in range(200)]
            step = functools.partial(_clik_step, clik, targets)
            rows.append((f"clik ({method})", n_runs, _time_it(step, seconds)))
    return rows


def _torque(ctrl: Any, pre: list[tuple[np.ndarray, ...]], k: int) -> object:
    return ctrl.torque(*pre[k % len(pre)], DT)


def _clik_step(clik: Clik, targets: list[np.ndarray], k: int) -> object:
    return clik.step(targets[k % len(targets)], DT)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--batch", type=int, default=64, help="arms stepped together")
    parser.add_argument("--seconds", type=float, default=1.0, help="timing per entry [s]")
    args = parser.parse_args()
    rows = measure(args.batch, args.seconds)
    names = list(dict.fromkeys(r[0] for r in rows))
    table = {(r[0], r[1]): r[2] for r in rows}
    b = args.batch
    print(
        f"| controller | B=1 [µs/step] | B={b} [µs/step] | B={b} [µs/run-step] | speed-up per run |"
    )
    print("|---|---:|---:|---:|---:|")
    for name in names:
        single, batched = table[(name, 1)], table[(name, b)]
        speed_up = single * b / batched
        print(f"| {name} | {single:.1f} | {batched:.1f} | {batched / b:.2f} | {speed_up:.1f}x |")


if __name__ == "__main__":
    main()
