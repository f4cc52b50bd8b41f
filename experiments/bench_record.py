"""How much a Rerun recording adds to a run: record a 60 s, 1 kHz episode vs generate it.

Generating = stepping the Baxter scene in MuJoCo at 1 kHz for 60 s while copying every body's pose
(``robot/xpos``, ``robot/xquat``) into preallocated arrays, plus computing the ~30 plotted
series of one tracking and one admittance group with numpy. This is a lower bound on a real run
(no controllers), so the percentage printed is an upper bound on what recording adds.

Recording = ``record_episode`` of the same episode (scalar plots at full rate, the 3D view at
50 Hz, blueprint, temp file + rename), and, for comparison, with the 3D view at full rate, and
with the plots at 100 Hz (``plot_rate_hz``, smaller files for sweeps).

Usage: ``python experiments/bench_record.py [--seconds 60] [--repeats 3]``. Prints the figures.
"""

from __future__ import annotations

import argparse
import statistics
import tempfile
import time
from pathlib import Path

import mujoco
import numpy as np

from admittance_bench.record import record_episode
from admittance_bench.record.layout import scalar_series


def chain_xml(n_bodies: int) -> str:
    """A hinge chain of capsules, used when the Baxter scene is not available."""
    body = ""
    for i in range(n_bodies - 1, -1, -1):
        body = (
            f'<body name="link{i}" pos="0 0 0.1"><joint axis="0 1 0" damping="0.05"/>'
            f'<geom type="capsule" size="0.02 0.05" pos="0 0 0.05" group="2"/>{body}</body>'
        )
    return f'<mujoco><option timestep="0.001"/><worldbody>{body}</worldbody></mujoco>'


def load_model() -> tuple[mujoco.MjModel, str]:
    try:
        from admittance_bench.assets import scene_path

        path = scene_path("scene.xml")
        return mujoco.MjModel.from_xml_path(str(path)), path.name
    except Exception:  # no Baxter assets in this checkout: a 20-body chain instead
        return mujoco.MjModel.from_xml_string(chain_xml(20)), "20-link chain"


def generate(model: mujoco.MjModel, seconds: float, rate_hz: float) -> dict[str, np.ndarray]:
    """Simulate and build the episode (module docstring)."""
    model.opt.timestep = 1.0 / rate_hz
    data = mujoco.MjData(model)
    n = int(round(seconds * rate_hz)) + 1
    xpos = np.empty((n, model.nbody, 3))
    xquat = np.empty((n, model.nbody, 4))
    times = np.empty(n)
    rng = np.random.default_rng(0)
    data.qvel[:] = 0.1 * rng.normal(size=model.nv)
    for i in range(n):
        times[i] = data.time
        xpos[i] = data.xpos
        xquat[i] = data.xquat
        mujoco.mj_step(model, data)
    t = times
    q_d = np.zeros((n, 7))
    q_d[:, 1] = np.sin(t / 10)
    q = q_d + 0.01 * np.sin(np.arange(7)[None, :] + 3 * t[:, None])
    g = "tracking/prbfnn"
    ep = {
        "robot/time": t, "robot/xpos": xpos, "robot/xquat": xquat,
        f"{g}/time": t, f"{g}/q": q, f"{g}/q_d": q_d, f"{g}/joint_error": q_d[:, 1] - q[:, 1],
        f"{g}/F": np.cos(t), f"{g}/F_hat": np.cos(t) + 0.1 * np.sin(7 * t),
        f"{g}/weights": np.cumsum(1e-3 * rng.normal(size=(n, 8)), axis=0),
        f"{g}/nodes": np.minimum(256 + t, 300.0),
    }  # fmt: skip
    k = t[:: int(round(rate_hz / 100))]  # the admittance loop at 100 Hz
    a = "admittance/critic"
    ep |= {
        f"{a}/time": k, f"{a}/x": np.exp(-k), f"{a}/x_d": 0.98 ** (100 * k), f"{a}/x_r": np.exp(-k),
        f"{a}/force": -np.exp(-k), f"{a}/gain": np.stack([np.sin(k), np.cos(k)], axis=1),
        f"{a}/gain_lqr": np.stack([np.sin(k), np.cos(k)], axis=1),
    }  # fmt: skip
    return ep


def median_time(fn, repeats: int) -> float:
    runs = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        runs.append(time.perf_counter() - t0)
    return statistics.median(runs)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seconds", type=float, default=60.0, help="episode length [s]")
    parser.add_argument("--rate", type=float, default=1000.0, help="sample rate [Hz]")
    parser.add_argument("--repeats", type=int, default=3, help="recordings written per timing")
    args = parser.parse_args()

    model, scene = load_model()
    episode: dict[str, np.ndarray] = {}

    def gen() -> None:
        episode.clear()
        episode.update(generate(model, args.seconds, args.rate))

    t_gen = median_time(gen, args.repeats)
    n_lines = len(scalar_series(episode))
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp) / "recording.rrd"
        t_rec = median_time(lambda: record_episode(out, episode, model), args.repeats)
        size = out.stat().st_size
        full = Path(tmp) / "full.rrd"
        t_full = median_time(
            lambda: record_episode(full, episode, model, pose_rate_hz=None), args.repeats
        )
        size_full = full.stat().st_size
        small = Path(tmp) / "small.rrd"
        t_small = median_time(
            lambda: record_episode(small, episode, model, plot_rate_hz=100.0), args.repeats
        )
        size_small = small.stat().st_size

    n = episode["robot/time"].shape[0]
    print(f"scene: {scene} ({model.nbody} bodies, {len(model.geom_group)} geoms)")
    print(f"episode: {args.seconds:g} s at {args.rate:g} Hz = {n} samples, {n_lines} plot lines")
    print(f"generate (mj_step + copy poses + series): {t_gen * 1e3:8.1f} ms")
    print(
        f"record, 3D at 50 Hz:                      {t_rec * 1e3:8.1f} ms"
        f"  = {100 * t_rec / t_gen:5.1f} % of generating, file {size / 1e6:.1f} MB"
    )
    print(
        f"record, 3D at full rate:                  {t_full * 1e3:8.1f} ms"
        f"  = {100 * t_full / t_gen:5.1f} % of generating, file {size_full / 1e6:.1f} MB"
    )
    print(
        f"record, 3D 50 Hz, plots at 100 Hz:        {t_small * 1e3:8.1f} ms"
        f"  = {100 * t_small / t_gen:5.1f} % of generating, file {size_small / 1e6:.1f} MB"
    )
    print(f"(median of {args.repeats} runs each)")


if __name__ == "__main__":
    main()
