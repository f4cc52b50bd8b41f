"""All seven right-arm joints on a moving reference at once, under each inner controller.

Run:  python experiments/inner_loop/seven_joints.py [--inner pd computed_torque rbfnn prbfnn]
      [--keyframe home] [--duration 30] [--amplitude 0.3] [override ...]

Every joint i tracks q_d,i = q_i(0) + A sin(t / T_i) (T_i from 4 s to 10 s, different per joint,
so the hand moves in 3-D) in free space (baxter_assets/scene.xml), the left arm held; control at
every physics step, as in ``experiment=tracking``. The networks run with one network per joint
(``inner.networks=per_joint``, ``nn_joints`` = all seven). Trailing arguments are config
overrides of the networks (e.g. ``inner.learning_rate=2``), given before ``--inner``.

Prints per controller and joint: the RMS and peak tracking error after ``--eval-start``, the
peak joint speed, and the range each network input [q, q̇, α, α̇] swept (what the lattice box of
that joint must cover), or the time and reason a run diverged.
"""

from __future__ import annotations

import argparse

import numpy as np

from admittance_bench.assets import scene_path
from admittance_bench.config.build import instantiate
from admittance_bench.env.arm import ArmHold
from admittance_bench.env.physics import physics
from admittance_bench.env.sim import load_model
from admittance_bench.robot import LEFT_ARM, RIGHT_ARM
from admittance_bench.run.compose import compose_config

PERIODS_S = np.array([10.0, 8.0, 9.0, 7.0, 6.0, 5.0, 4.0])  # T_i of q_d,i = q0 + A sin(t / T_i)


def run(option: str, args: argparse.Namespace) -> dict[str, np.ndarray | str]:
    overrides = [f"inner={option}"]
    if option in ("rbfnn", "prbfnn"):
        overrides += ["inner.networks=per_joint", *args.overrides]
    cfg = compose_config(overrides)
    model = load_model(scene_path("scene.xml"), timestep=cfg.scene.timestep_s)
    sim = physics(model, 1, RIGHT_ARM, 1)
    sim.qvel_limit = float(cfg.scene.max_joint_speed_rad_s)
    sim.reset(args.keyframe)
    hold = ArmHold(model, LEFT_ARM)
    hold.reset(sim.one.data)
    ctrl = instantiate(cfg.inner, "inner", nn_joints=list(range(7)), joints=list(RIGHT_ARM),
                       model=model)  # fmt: skip
    ctrl.reset(1, 0)
    kp = np.asarray(ctrl.telemetry().kp, dtype=float)
    dt = float(model.opt.timestep)
    steps = int(round(args.duration / dt))
    q0 = sim.q().copy()
    w = 1.0 / PERIODS_S
    err = np.zeros((steps, 7))
    speed = np.zeros((steps, 7))
    z = np.zeros((steps, 4, 7))
    ctrl_full = np.zeros((1, model.nu))
    stopped = ""
    k = 0
    for k in range(steps):
        t = k * dt
        q, dq = sim.q(), sim.dq()
        q_r = q0 + args.amplitude * np.sin(w * t)
        dq_r = np.broadcast_to(args.amplitude * w * np.cos(w * t), q.shape)
        ddq_r = np.broadcast_to(-args.amplitude * w * w * np.sin(w * t), q.shape)
        e_p = q_r - q
        z[k] = np.stack([q[0], dq[0], (dq_r + kp * e_p)[0], (ddq_r + kp * (dq_r - dq))[0]])
        err[k], speed[k] = e_p[0], dq[0]
        tau = ctrl.torque(q, dq, q_r, dq_r, ddq_r, np.zeros((1, 7)), dt)
        ctrl_full[:, hold.actuator] = hold.torque_of(sim.qpos, sim.qvel, sim.qfrc_bias)
        sim.step(tau, ctrl_full)
        if not sim.alive[0]:
            stopped = sim.reasons[0]
            break
    n = k + 1
    window = slice(min(int(round(args.eval_start / dt)), n - 1), n)
    return {
        "rms": np.sqrt(np.mean(err[window] ** 2, axis=0)),
        "peak": np.abs(err[window]).max(axis=0),
        "speed": np.abs(speed[:n]).max(axis=0),
        "z_min": z[:n].min(axis=0),  # (4, 7)
        "z_max": z[:n].max(axis=0),
        "stopped": stopped,
        "error": err[:n],  # (T, 7) [rad]
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument(
        "--inner", nargs="+", default=["pd", "computed_torque", "rbfnn", "prbfnn"],
        help="inner-loop controllers to compare",
    )  # fmt: skip
    parser.add_argument("--keyframe", default="home", help="start pose (a keyframe of the scene)")
    parser.add_argument("--duration", type=float, default=30.0, help="[s]")
    parser.add_argument("--eval-start", type=float, default=10.0, help="[s]")
    parser.add_argument("--amplitude", type=float, default=0.3, help="A [rad]")
    parser.add_argument("overrides", nargs="*", help="the app's KEY=VALUE overrides")
    args = parser.parse_args()
    names = [j.removeprefix("right_") for j in RIGHT_ARM]
    print(f"keyframe {args.keyframe}, A = {args.amplitude} rad, {args.duration} s, "
          f"errors over [{args.eval_start} s, end]\n")  # fmt: skip
    print("| inner | " + " | ".join(names) + " |")
    print("|---|" + "---|" * 7)
    ranges = {}
    for option in args.inner:
        res = run(option, args)
        if res["stopped"]:
            print(f"| {option} | diverged: {res['stopped']} |")
            continue
        triples = zip(res["rms"], res["peak"], res["speed"], strict=True)
        cells = [f"{1e3 * r:.1f} / {1e3 * p:.0f} / {s:.2f}" for r, p, s in triples]
        print(f"| {option} | " + " | ".join(cells) + " |")
        ranges[option] = res
    print("\ncells: RMS error [mrad] / peak error [mrad] / peak speed [rad/s]\n")
    for option, res in ranges.items():
        print(f"{option}: range of [q, dq, alpha, dalpha] per joint (min .. max)")
        for i, name in enumerate(names):
            lo, hi = res["z_min"][:, i], res["z_max"][:, i]
            spans = ", ".join(f"{a:.2f}..{b:.2f}" for a, b in zip(lo, hi, strict=True))
            print(f"  {name}: {spans}")


if __name__ == "__main__":
    main()
