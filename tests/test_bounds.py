"""A finite run that crosses a bound of the ``bounds`` group ends diverged (``run.bounds``): at
the model level and in the full loop, built-in and custom controllers, alone and in a batch."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from omegaconf import OmegaConf
from test_batched import SHORT_STACK, assert_same_outcome, quiet

from admittance_bench.assets import scene_path
from admittance_bench.control.admittance import greedy_rollout
from admittance_bench.env.physics import BatchPhysics, DataPhysics
from admittance_bench.env.presets import discrete_sequence
from admittance_bench.env.sim import load_model
from admittance_bench.errors import ConfigError
from admittance_bench.robot import RIGHT_ARM
from admittance_bench.run.admittance import desired_realizations, lqr_reference_gains
from admittance_bench.run.app import run
from admittance_bench.run.bounds import Bounds, Monitor, derive
from admittance_bench.run.compose import compose_config
from admittance_bench.run.full_stack import full_stack
from admittance_bench.run.outcome import Stopped

NODE = OmegaConf.create({"factor": 100.0, "force_N": None, "position": None, "workspace_m": 0.5,
                         "cost": None, "gain": None, "torque_hold_s": 1.0})  # fmt: skip
UNSTABLE = ["outer=fixed", "outer.gain=[-2,2]"]


class GrowingAdmittance:
    """A user's outer loop whose gain grows by 5 % a sample, without bound."""

    def __init__(self, growth: float = 1.05):
        self.growth = growth

    def reset(self, n_runs: int, seed: object) -> None:
        self.gain = np.tile([[[-0.1, 0.1]]], (n_runs, 1, 1))

    def admittance_gain(self, k: int) -> np.ndarray:
        return self.gain

    def act(self, chi: np.ndarray, k: int) -> np.ndarray:
        return np.einsum("bmn,bn->bm", self.gain, chi)

    def update(self, chi, f, chi_next, k, learn=None) -> None:  # type: ignore[no-untyped-def]
        self.gain = self.gain * self.growth

    def diagnostics(self) -> dict:
        return {}


def test_monitor_reports_the_first_bound_each_row_crosses() -> None:
    bounds = Bounds(force_N=10.0, position=1.0, cost=5.0, gain=2.0)
    monitor = Monitor(bounds, 4, S=1.0, R=1.0)
    t = np.array([0.5, 0.5, 0.5, 0.5])
    x, x_d = np.array([0.0, 2.0, 0.0, 0.0]), np.zeros(4)
    f, gain = np.array([11.0, 0.0, 0.0, np.nan]), np.zeros((4, 2))
    gain[2] = [0.0, -3.0]
    crossed = dict(monitor(t, x, x_d, f, f, gain))
    assert sorted(crossed) == [0, 1, 2, 3]
    assert crossed[0] == "force 11 N beyond the bound 10 N (bounds.force_N) at t=0.5000 s"
    assert crossed[1].startswith("position 2 beyond the bound 1 (bounds.position)")
    assert crossed[2].startswith("gain max |iota| 3 beyond the bound 2 (bounds.gain)")
    assert crossed[3].startswith("force non-finite beyond")
    # the running cost is (57): sum S (x - x_d)^2 + R f^2, crossed once the sum passes 5
    monitor = Monitor(bounds, 1, S=2.0, R=0.5)
    one = (np.zeros(1), np.array([1.0]), np.zeros(1), np.array([1.0]), np.array([1.0]))
    assert monitor(*one, np.zeros((1, 2))) == []  # 2.5
    assert monitor(*one, np.zeros((1, 2))) == []  # 5.0: not beyond
    (hit,) = monitor(*one, np.zeros((1, 2)))
    assert hit[1].startswith("running cost (57) 7.5 beyond the bound 5 (bounds.cost)")
    assert monitor(*one, np.zeros((1, 2)), alive=np.zeros(1, bool)) == []  # dead rows: none


def test_derived_bounds_are_the_factor_times_the_lqrs_own_episode() -> None:
    cfg = compose_config(["experiment=admittance"])
    samples, S, R, G = 2000, 1.0, 1.0, 0.98
    A_e, B_e = discrete_sequence(cfg.env, samples)
    K = lqr_reference_gains(A_e, B_e, S, R, G)
    x_d = desired_realizations(samples, G, 1.0, [0], 50, True)[:, 0]
    b = derive(NODE, A_e, B_e, K, x_d, S, R, 0.0, 50)
    # the LQR's episode, by hand: f = K_k [x, x_d], x' = a x + b f
    x, f, cost = 0.0, np.zeros(samples), 0.0
    xs = np.zeros(samples)
    for k in range(samples):
        f[k] = K[k, 0] * x + K[k, 1] * x_d[k]
        xs[k] = x
        cost += (x - x_d[k]) ** 2 + f[k] ** 2
        x = A_e[k] * x + B_e[k] * f[k]
    assert b.force_N == pytest.approx(100 * max(np.abs(f).max(), 1.0))
    assert b.position == pytest.approx(100 * max(np.abs(xs).max(), np.abs(x_d[0])))
    assert b.cost == pytest.approx(1e4 * max(cost, 40 * (max(np.abs(f).max(), 1) ** 2 + 1)))
    assert b.gain == pytest.approx(100.0)  # max |K| < 1: the floor
    # S = 0: the LQR does nothing (K = 0), the floors keep every bound positive
    zero = derive(NODE, A_e, B_e, 0 * K, x_d, 0.0, R, 0.0, 50)
    assert zero.force_N == 100.0 and zero.gain == 100.0 and zero.cost > 0
    # a value set in the config is taken as it is; MuJoCo's position is the workspace
    fixed = OmegaConf.merge(NODE, {"force_N": 7.0, "gain": 3.0})
    mj = derive(fixed, A_e, B_e, K, x_d, S, R, 0.0, 50, force_scale=1000.0, workspace=True)
    assert (mj.force_N, mj.gain, mj.position, mj.position_key) == (
        7.0, 3.0, 0.5, "bounds.workspace_m")  # fmt: skip


def test_bounds_keys_are_validated() -> None:
    from admittance_bench.config.validate import validate

    for key, value in [("factor", 0), ("force_N", -1.0), ("torque_hold_s", 0.0)]:
        with pytest.raises(ConfigError, match=f"bounds.{key}="):
            validate(compose_config(["experiment=admittance", f"bounds.{key}={value}"]))


def test_an_unstable_fixed_gain_on_the_model_diverges_at_the_sample_it_crosses(
    tmp_path: Path,
) -> None:
    cfg = compose_config(["experiment=admittance", "recorder=off", *UNSTABLE])
    metrics = run(cfg, tmp_path)
    assert metrics["status"] == "diverged"
    reason = metrics["reason"]
    assert "force" in reason and "bounds.force_N" in reason and "admittance/fixed" in reason
    # the sample, independently: the fixed gain's episode on the same x_d and model
    samples, period = 2000, 0.01
    A_e, B_e = discrete_sequence(cfg.env, samples)
    x_d = desired_realizations(samples, 0.98, 1.0, [0], 50, True)[:, 0]
    _, f = greedy_rollout(A_e, B_e, x_d, np.tile([-2.0, 2.0], (samples, 1)), 0.0)
    K = lqr_reference_gains(A_e, B_e, 1.0, 1.0, 0.98)
    _, f_lqr = greedy_rollout(A_e, B_e, x_d, K, 0.0)
    k = int(np.flatnonzero(np.abs(f) > 100 * np.abs(f_lqr).max())[0])
    assert f"sample {k}" in reason and f"t={k * period:.4f} s" in reason
    assert metrics["stopped_at"]["step"] == k
    on_disk = json.loads((tmp_path / "metrics.json").read_text())
    assert on_disk["admittance"]["baseline"]["controller"] == "lqr"  # the LQR's block is kept


def test_the_command_line_exits_1_on_an_unstable_fixed_gain(tmp_path: Path) -> None:
    cmd = [sys.executable, "-m", "admittance_bench.cli", "experiment=admittance", "recorder=off",
           *UNSTABLE, f"hydra.run.dir={tmp_path}"]  # fmt: skip
    done = subprocess.run(cmd, capture_output=True, text=True, timeout=180)
    assert done.returncode == 1, done.stderr
    assert json.loads((tmp_path / "metrics.json").read_text())["status"] == "diverged"


def test_a_custom_outer_loop_whose_gain_grows_diverges(tmp_path: Path) -> None:
    env = {**os.environ, "PYTHONPATH": str(Path(__file__).parent)}
    cmd = [sys.executable, "-m", "admittance_bench.cli", "experiment=admittance", "recorder=off",
           "outer=custom", "outer._target_=test_bounds.GrowingAdmittance",
           f"hydra.run.dir={tmp_path}"]  # fmt: skip
    done = subprocess.run(cmd, env=env, capture_output=True, text=True, timeout=180)
    assert done.returncode == 1, done.stderr
    metrics = json.loads((tmp_path / "metrics.json").read_text())
    # 0.1 * 1.05^k passes the gain bound 100 (factor x the floor 1) at k = ceil(ln 1000 / ln 1.05)
    assert metrics["status"] == "diverged" and "admittance/custom" in metrics["reason"]
    assert "bounds." in metrics["reason"]
    assert metrics["stopped_at"]["step"] <= int(np.ceil(np.log(1000) / np.log(1.05))) + 1


def test_full_loop_rows_diverge_by_bounds_alone_and_in_a_batch_without_stopping_the_others(
) -> None:  # fmt: skip
    """Gain bound 10: the fixed gain [-40, 40] crosses it at its first sample, [0.35, -0.53]
    never; the batch gives each row what it gives alone."""
    cfgs = [
        compose_config(SHORT_STACK + ["outer=fixed", "bounds.gain=10"] + extra)
        for extra in (["outer.gain=[0.35,-0.53]"], ["outer.gain=[-40,40]"])
    ]
    batched = full_stack(cfgs, quiet)
    for cfg, result in zip(cfgs, batched, strict=True):
        (single,) = full_stack([cfg], quiet)
        assert_same_outcome(single, result)
    assert not isinstance(batched[0], Stopped), batched[0]
    assert isinstance(batched[1], Stopped)
    assert batched[1].reason.startswith("gain max |iota| 40 beyond the bound 10 (bounds.gain)")
    assert batched[1].reason.endswith("full_stack/fixed+prbfnn, sample 0")


@pytest.mark.parametrize("rows", [1, 2])
def test_a_torque_held_at_its_limit_kills_its_row_after_the_hold_time(rows: int) -> None:
    model = load_model(scene_path("scene.xml"))
    sim = DataPhysics(model, RIGHT_ARM) if rows == 1 else BatchPhysics(model, rows, RIGHT_ARM)
    sim.reset("home")
    sim.torque_hold_s = 0.01  # 10 steps of 1 ms
    high = model.actuator_ctrlrange[sim.actuator[1], 1]  # right_s1: 100 N m
    tau = np.zeros((rows, 7))
    tau[0, 1] = 2 * high  # beyond the limit: MuJoCo applies the limit
    tau[1:, 1] = 0.5 * high
    ctrl = np.zeros((rows, model.nu))
    steps = 0
    while sim.alive[0] and steps < 100:
        sim.step(tau, ctrl)
        steps += 1
    dt = float(model.opt.timestep)
    assert steps == int(np.floor(0.01 / dt + 1e-9)) + 1  # held longer than 10 steps
    assert "joint right_s1 torque held at its limit 100 N m" in sim.reasons[0]
    assert "bounds.torque_hold_s=0.01" in sim.reasons[0]
    assert sim.alive[1:].all()  # a row below its limit goes on


class RowGains:
    """Fixed gains, one per row (the first rows' of ``gains``)."""

    def __init__(self, gains: list[list[float]]):
        self.all = np.array(gains, dtype=float)

    def reset(self, n_runs: int, seed: object) -> None:
        self.gain = self.all[:n_runs, None, :]  # (B, 1, 2)

    def admittance_gain(self, k: int) -> np.ndarray:
        return self.gain

    def act(self, chi: np.ndarray, k: int) -> np.ndarray:
        return np.einsum("bmn,bn->bm", self.gain, chi)

    def update(self, chi, f, chi_next, k, learn=None) -> None:  # type: ignore[no-untyped-def]
        pass


def test_model_level_batch_freezes_a_row_that_crosses_a_bound_and_not_the_others() -> None:
    from admittance_bench.run.rate_map import simulate_batch

    cfg = compose_config(["experiment=admittance"])
    samples = 400
    A_e, B_e = discrete_sequence(cfg.env, samples)
    K = lqr_reference_gains(A_e, B_e, 1.0, 1.0, 0.98)
    x_d = desired_realizations(samples, 0.98, 1.0, [0, 0], 50, True)
    bounds = [derive(NODE, A_e, B_e, K, x_d[:, b], 1.0, 1.0, 0.0, 50) for b in range(2)]
    both = simulate_batch(RowGains([[0.3, -0.5], [-2.0, 2.0]]), A_e, B_e, 0.98, 0.0, 1.0,
                          [0, 0], 50, True, Monitor(bounds, 2, 1.0, 1.0))  # fmt: skip
    alone = simulate_batch(RowGains([[0.3, -0.5]]), A_e, B_e, 0.98, 0.0, 1.0, [0], 50, True,
                           Monitor(bounds[:1], 1, 1.0, 1.0))  # fmt: skip
    assert both["alive"].tolist() == [True, False]
    np.testing.assert_array_equal(both["force"][:, 0], alone["force"][:, 0])
    # the unstable row stops at the sample its force passes its bound; NaN after it
    k = int(np.flatnonzero(np.isnan(both["force"][:, 1]))[0])
    assert abs(both["force"][k - 1, 1]) <= bounds[1].force_N
    _, f = greedy_rollout(A_e, B_e, x_d[:, 1], np.tile([-2.0, 2.0], (samples, 1)), 0.0)
    assert abs(f[k]) > bounds[1].force_N


def test_the_full_loops_replay_of_gains_that_do_not_stabilize_model_4_is_unstable() -> None:
    """iota = [-40, 40] on eq. (76): the replay's closed loop a_k + b_k iota_x has modulus > 2 at
    every sample (ground truth: over 60 samples it grows by more than 2^59, far beyond every
    bound), so the replay is unstable and no ratio is written. The loop itself, whose reference
    is clamped (max_depth_m), ends ok once its amplification bound is lifted (it stops it
    otherwise: the test above)."""
    from admittance_bench.run.full_stack import stack_pass

    lifted = ["outer=fixed", "outer.gain=[-40,40]", "bounds.amplification=1e300"]
    cfg = compose_config(SHORT_STACK + lifted)
    ((adm, _, series),) = stack_pass([cfg], "outer", "inner", quiet)
    A_e, B_e = discrete_sequence(cfg.env, 1000)
    assert (np.abs(A_e - 40.0 * B_e) > 2.0).all()
    assert adm["model_replay"] == "unstable" and adm["model_replay_cost_ratio"] is None
    assert "cost_ratio" not in adm


def _amplification_crossing(cfg: Any, task: str, gain_x: np.ndarray) -> tuple[int, float]:
    """Ground truth for the contact loops: the first sample at which |prod_j (a_j + b_j iota_x,j)|
    since x_d's last restart passes factor² x max(1, the LQR's own), and that bound."""
    part, period = cfg.experiment[task], float(cfg.env.period_s)
    settle, samples = round(part.settle_s / period), round(part.duration_s / period)
    restart = round(part.xd_restart_s / period)
    A, B = discrete_sequence(cfg.env, settle + samples)
    A, B = A[settle:], B[settle:]
    K = lqr_reference_gains(A, B, float(cfg.admittance.S), float(cfg.admittance.R),
                            float(cfg.admittance.G))  # fmt: skip

    def logs(g: np.ndarray) -> np.ndarray:
        out, log = np.zeros(samples), 0.0
        for k in range(samples):
            log = 0.0 if restart and k % restart == 0 else log
            log += np.log(abs(A[k] + B[k] * g[k]))
            out[k] = log
        return out

    bound = 1e4 * max(1.0, float(np.exp(logs(K[:, 0]).max())))
    beyond = np.flatnonzero(logs(gain_x) > np.log(bound))
    return (int(beyond[0]) if beyond.size else -1), bound


def _contact_config(task: str, *extra: str) -> Any:
    at = f"experiment.{task}."
    return compose_config([
        f"experiment={task}", "recorder=off", "experiment.record_timings=false",
        at + "settle_s=0.2", at + "duration_s=1.2", at + "eval_start_s=0.6", "inner=pd",
        "inner@baseline_inner=computed_torque", *extra,
    ])  # fmt: skip


@pytest.mark.parametrize("task", ["full_stack", "press3d", "wipe"])
def test_an_unstable_or_growing_gain_diverges_in_every_contact_task_alone_and_in_a_batch(
    task: str,
) -> None:
    """The reference x_r is clamped (max_depth_m), so neither a fixed gain that does not
    stabilize model (4) nor a gain growing without bound moves the hand out of bounds; the
    admittance's amplification on model (4) stops them, at the sample computed here by hand. A
    stable row in the same batch runs on, as it runs alone."""
    from admittance_bench.run.full_stack import full_stack
    from admittance_bench.run.interaction import interaction

    def part(cfgs: list[Any]) -> list[Any]:
        if task == "full_stack":
            return full_stack(cfgs, quiet)
        return interaction(task, cfgs, quiet)

    cfgs = [
        _contact_config(task, "outer=fixed", "outer.gain=[0.35,-0.53]"),
        _contact_config(task, *UNSTABLE),
        _contact_config(task, "outer=custom", "outer._target_=test_bounds.GrowingAdmittance"),
    ]
    batched = part(cfgs)
    for cfg, result in zip(cfgs, batched, strict=True):
        (single,) = part([cfg])
        assert_same_outcome(single, result)
    assert not isinstance(batched[0], Stopped), batched[0]
    samples = len(batched[0][1][f"{task}/fixed+pd/time"])
    k, bound = _amplification_crossing(cfgs[1], task, np.full(samples, -2.0))
    assert 0 <= k < samples - 1  # within the episode: the test can fail
    unstable = batched[1].reason
    assert unstable.startswith("admittance amplification on model (4)"), unstable
    assert f"beyond the bound {bound:.4g} (bounds.amplification)" in unstable
    assert unstable.endswith(f"{task}/fixed+pd, sample {k}")
    assert batched[1].location["step"] == k
    growing = batched[2].reason
    assert "(bounds." in growing and f"{task}/custom+pd, sample " in growing
    k_g, _ = _amplification_crossing(cfgs[2], task, -0.1 * 1.05 ** np.arange(samples))
    # the gain passes 100 (bounds.gain) at k = 142; the amplification passes its bound first
    assert 0 <= k_g < 142 and growing.endswith(f"sample {k_g}"), (growing, k_g)


def test_the_command_line_exits_1_on_an_unstable_fixed_gain_in_the_full_loop(
    tmp_path: Path,
) -> None:
    cmd = [sys.executable, "-m", "admittance_bench.cli", "experiment=full_stack", "recorder=off",
           *UNSTABLE, "experiment.full_stack.settle_s=0.2", "experiment.full_stack.duration_s=1.2",
           "experiment.full_stack.eval_start_s=0.6", f"hydra.run.dir={tmp_path}"]  # fmt: skip
    done = subprocess.run(cmd, capture_output=True, text=True, timeout=300)
    assert done.returncode == 1, done.stderr
    metrics = json.loads((tmp_path / "metrics.json").read_text())
    assert metrics["status"] == "diverged" and "bounds.amplification" in metrics["reason"]
    assert metrics["full_stack"]["admittance"]["baseline"]["controller"] == "lqr"  # kept
