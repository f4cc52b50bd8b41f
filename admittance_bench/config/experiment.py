"""Schema of the ``experiment`` group: which parts run, and every choice the paper leaves open."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any


@dataclass
class TrackingPart:
    """Sec. IV-A: joint ``joint`` of the right arm tracks q_d = amplitude sin(t / time_scale)."""

    duration_s: float = 20.0
    eval_start_s: float = 5.0  # the transient before it is excluded from the error metrics
    joint: str = "right_s1"
    amplitude_rad: float = 1.0
    time_scale_s: float = 10.0  # q_d = sin(t / 10) in the paper
    keyframe: str = "zero"  # the paper's x(0) = 0
    scene: str = "scene.xml"  # free motion: no contact in Sec. IV-A
    weights_logged: int = 16  # how many NN weights the recording keeps (Figs. 11-12)


@dataclass
class AdmittancePart:
    """Sec. IV-B on the exact discrete environment model x_{k+1} = A_e(k) x_k + B_e(k) f_k."""

    duration_s: float = 20.0  # samples = duration_s / env.period_s
    eval_start_s: float = 10.0  # at least two periods of eq. (76) before the window
    x0: float = 0.0  # initial position (normalized units, eq. (76))
    xd0: float = 1.0  # initial desired position; x_d(k+1) = G x_d(k)
    # x_d decays (G = 0.98: 2 % of xd0 after 2 s) and nothing excites it again, so it restarts
    # every xd_restart_s [s] (0: never): x_d ~ N(0, xd0^2) ("random") or x_d = xd0 ("fixed")
    xd_restart_s: float = 0.5
    xd_restart: str = "random"


@dataclass
class FullStackPart:
    """Fig. 1 in MuJoCo: plugin environment, outer loop, CLIK, inner loop."""

    duration_s: float = 10.0
    eval_start_s: float = 2.0
    # the joints CLIK moves; the others are held at the start pose. The paper tests joint s1 alone
    # ("other joints are fixed"), and then the NN input Z of s1 determines the whole arm's F.
    active_joints: list[str] = field(default_factory=lambda: ["right_s1"])
    # the interaction direction u: "motion" (the hand's motion direction J/|J| of a single active
    # joint at the start; the surface is placed across it) or "scene" (the scene's surface normal)
    direction: str = "motion"
    # the inactive right-arm joints are fixed by PD + true bias (the paper's "others fixed")
    # rather than by the inner loop (whose adaptive term, seeing only s1's Z, can make them ring)
    hold_others: bool = True
    surface_gap_m: float = 0.0  # distance from the hand to the surface at the start [m]
    # the inner loop holds the start pose (and learns gravity) first; the RBFNN hold error is
    # ~50 mm after 2 s, ~7 mm from 8 s on (measured) [s]
    settle_s: float = 8.0
    depth_m: float = 0.02  # x_d(0): desired penetration into the surface [m]
    xd_restart_s: float = 2.5  # x_d restarts every xd_restart_s [s] (0: never) ...
    # ... from depth_m ("fixed") or from depth_m |z|, z ~ N(0, 1) from the run's seed ("random")
    xd_restart: str = "fixed"
    reference: str = "integral"  # how x_r comes from the admittance model: integral | solve
    iota_x_min: float = 1e-3  # |iota_x| below it: x_r = x_d (the model fixes no position)
    integral_gain: float = 0.01  # k_f of reference=integral [m per normalized force unit]
    max_depth_m: float = 0.05  # x_r <= max_depth_m (safety) [m]
    force_limit_N: float = 30.0  # abs(f*) <= force_limit_N: a bound on the demanded force [N]
    min_depth_m: float = 0.0  # x_r >= min(x_r(0), min_depth_m) [m] (< 0: may retract behind)
    reference_lowpass_s: float = 0.0  # first-order filter of the solved x_r (solve only) [s]
    rate_limit_m_s: float = 0.0  # |x_r(k+1) - x_r(k)| <= rate_limit_m_s T (0: none) [m/s]
    smoothing_rad_s: float = 60.0  # x_r -> CLIK via a critically damped filter (0: off) [rad/s]
    learn_in_contact_only: bool = True  # outer.update only while model (4) holds (f < 0)
    length_scale_m: float = 0.02  # the outer loop sees x / ell, f / (force_scale ell) [m]
    # where the outer controller's exploration e_k (in its normalized force units) enters the
    # loop: "torque" (f* = iota chi; the joints push the hand by exploration_torque_N e along u:
    # the exploratory force of eq. (42) applied by the actuators), "force" (f* = iota chi + e,
    # through the integral admittance and the position loop) or "reference" (f* = iota chi,
    # x_r moved by exploration_reference_m e); experiments/full_stack/README.md compares them
    exploration: str = "torque"
    exploration_reference_m: float = 0.003  # [m per normalized force unit] (reference only)
    exploration_torque_N: float = 1.0  # [N per normalized force unit] (torque only)
    # from this time of the episode on [s] the loop applies the greedy f* = iota chi (no
    # exploration, the learners still learn), so that the force shows the learned policy's
    # settling; 0: exploration throughout
    greedy_after_s: float = 0.0
    # the learners' transitions: "sampled" (x_k, f_k) -> x_{k+1}, model (4) at the sample
    # instants; "averaged": the period's mean penetration and measured force,
    # (mean x_k, mean f_k) -> mean x_k + x_{k+1} - x_k, which C x' + K x = -f with K, C held over
    # the period satisfies exactly (run.admittance_step)
    transitions: str = "averaged"


@dataclass
class BenchmarkPart:
    """Speed of the closed loop against bare mj_step (``experiment=benchmark``)."""

    # the loop timed: full_stack (Fig. 1, one joint) or a seven-joint task (press3d, wipe), each
    # against bare mj_step of its own scene
    task: str = "full_stack"
    steps: int = 2000  # bare mj_step: steps per timed run, from the scene's keyframe
    repeats: int = 5  # timed runs (bare) and episodes (closed loop); the medians are reported
    batch_sizes: list[int] = field(default_factory=lambda: [1, 16, 64])  # batched runner
    episode_s: float = 2.0  # closed loop: the full stack's interaction phase per episode [s]
    # closed loop: its settling phase before it (inner loop only) [s]; a seven-joint task keeps
    # its own (experiment.<task>.settle_s, 3 s: shorter, the sagging hand leaves the workspace)
    settle_s: float = 0.5
    # recording on an episode of experiment.full_stack's own length (what a run records):
    # timed episodes with logging + .rrd and without, interleaved; 0: not measured
    full_episode_repeats: int = 3


# the learners of the rate map (run.rate_map.LEARNERS, the non-learner "dare", and the deep RL
# agents "sac", "ppo", trained at each rate with the rl.* settings: the rl extra)
DEEP_RL_LEARNERS = ("sac", "ppo")
RATE_MAP_LEARNERS = (
    "critic", "critic_time_local", "critic_bank", "identified", "dare", *DEEP_RL_LEARNERS,
)  # fmt: skip


@dataclass
class RateMapPart:
    """Every learner on eq. (76) at several rates of variation (``run.rate_map``), model level."""

    rates: list[float] = field(default_factory=lambda: [1.0, 0.4, 0.2, 0.1, 0.05])  # env.rate
    learners: list[str] = field(
        default_factory=lambda: [
            "critic",
            "critic_time_local",
            "critic_bank",
            "identified",
            "dare",
        ]
    )
    seeds: int = 3  # seeds seed, seed + 1, ..., one batch per (learner, rate)
    duration_s: float = 50.0
    eval_start_s: float = 10.0
    x0: float = 0.0
    xd0: float = 1.0
    xd_restart_s: float = 0.5
    xd_restart: str = "random"


@dataclass
class InteractionPart:
    """``press3d``: the right hand presses a planar compliant surface with all seven joints.

    The admittance acts along the surface normal as in ``full_stack`` (the same outer loop, scaling
    and learning mask; the keys below mean what they mean there), CLIK holds the hand's tangential
    position and orientation (position and orientation, ``clik`` with orientation on), the inner
    loop drives every joint. ``wipe`` adds a tangential ``path`` on the surface.
    """

    duration_s: float = 6.0
    eval_start_s: float = 2.0
    scene: str = "scene_press.xml"  # a scene with the contact plugin's surface on a mocap body
    # table (normal +z, pressed from above) or wall (normal -x, facing the robot)
    surface: str = "table"
    tilt_deg: float = 0.0  # the surface turned about the world y-axis [deg]
    # the surface's distance from the start pose (the pose CLIK holds) along the normal [m]: the
    # task places it there once the inner loop has settled, wherever the hand has sagged to
    gap_m: float = 0.0
    keyframe: str = "auto"  # the start pose; auto: "table" for the table, "home" for the wall
    # the joints whose [q, q_dot, alpha, alpha_dot] feed the inner networks (names of the arm)
    nn_joints: list[str] = field(
        default_factory=lambda: ["right_s0", "right_s1", "right_e0", "right_e1", "right_w0",
                                 "right_w1", "right_w2"]
    )  # fmt: skip
    # the inner networks on the task (replaces inner.networks of rbfnn and prbfnn): per_joint, one
    # network per joint of nn_joints on its own Z_i; shared, one on all their Z (p^(4 k) nodes)
    networks: str = "per_joint"
    settle_s: float = 3.0  # the inner loop holds the start pose first [s]
    depth_m: float = 0.02
    xd_restart_s: float = 2.5
    reference: str = "integral"
    iota_x_min: float = 1e-3
    integral_gain: float = 0.01
    max_depth_m: float = 0.05
    force_limit_N: float = 30.0
    min_depth_m: float = 0.0
    reference_lowpass_s: float = 0.0
    rate_limit_m_s: float = 0.0
    smoothing_rad_s: float = 60.0
    learn_in_contact_only: bool = True
    length_scale_m: float = 0.02
    workspace_m: float = 0.5  # a hand farther than this from its start diverges the row [m]
    # the tangential reference: none (held), line or circle (run/surface_task.py)
    path: str = "none"
    path_speed_m_s: float = 0.05  # the line's peak speed, the circle's speed [m/s]
    path_size_m: float = 0.1  # the line's length, the circle's radius [m]
    path_start_s: float = 1.0  # the path starts this long after the contact phase begins [s]
    path_ramp_s: float = 0.5  # the circle's speed ramps up over it [s]


START_POSE = {"table": "table", "wall": "home"}  # InteractionPart.keyframe=auto


def start_keyframe(part: Any) -> str:
    """The keyframe a task starts from (``keyframe``, or the surface's own for ``auto``)."""
    key = str(part.keyframe)
    return START_POSE.get(str(part.surface), "home") if key == "auto" else key


@dataclass
class WipePart(InteractionPart):
    """``wipe``: ``press3d`` plus a tangential line on the surface (choices in the task README)."""

    path: str = "line"


@dataclass
class ExperimentSchema:
    name: str = "paper"  # the option's name
    parts: list[str] = field(default_factory=lambda: ["tracking", "admittance", "full_stack"])
    tracking: TrackingPart = field(default_factory=TrackingPart)
    admittance: AdmittancePart = field(default_factory=AdmittancePart)
    full_stack: FullStackPart = field(default_factory=FullStackPart)
    benchmark: BenchmarkPart = field(default_factory=BenchmarkPart)
    rate_map: RateMapPart = field(default_factory=RateMapPart)
    press3d: InteractionPart = field(default_factory=InteractionPart)
    wipe: WipePart = field(default_factory=WipePart)
    record_timings: bool = True  # false: timing keys are null, so metrics.json is bit-identical
    # hydra/launcher=batched steps this run in a mujoco.batch with the sweep's other runs that
    # differ from it only in seed and controller parameters; false runs it alone
    batched: bool = True
