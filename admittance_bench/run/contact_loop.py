"""The contact loop: one stack of a contact experiment over B runs (full_stack, press3d, wipe).

``ContactLoop`` runs the stack; ``both_stacks`` runs the baseline stack and then the proposed one.
What differs between experiments is a ``ContactTask``.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import Any

import numpy as np
from omegaconf import DictConfig

from admittance_bench.assets import scene_path
from admittance_bench.config.build import instantiate
from admittance_bench.control.outer.seeding import child_seed, run_seeds
from admittance_bench.env.arm import ArmHold, InverseDynamics, PoseLog
from admittance_bench.env.physics import physics
from admittance_bench.env.presets import discrete_sequence, plugin_config
from admittance_bench.env.sensor import ForceSensor
from admittance_bench.env.sim import load_model
from admittance_bench.episode import Episode
from admittance_bench.errors import ConfigError, ModelError
from admittance_bench.metrics.layout import ROLE_OF_KEY
from admittance_bench.robot import LEFT_ARM, RIGHT_ARM
from admittance_bench.run import status
from admittance_bench.run.admittance import lqr_reference_gains
from admittance_bench.run.admittance_step import AdmittanceStep
from admittance_bench.run.bounds import Monitor, derive, located, nominal_desired
from admittance_bench.run.contact_step import Stages, StepArrays, physics_step
from admittance_bench.run.outcome import Stopped, diverged
from admittance_bench.run.rows import Rows, group_rows, key_of
from admittance_bench.run.stack_names import stack_group

STACKS = (("baseline_outer", "baseline_inner"), ("outer", "inner"))
SETTLING = -2  # the sample a row diverged in while settling
# the series every contact task records, per sample: name -> shape after (B, K)
COMMON_SERIES = {"time": (), "x": (), "x_d": (), "x_r": (), "x_f": (), "force": (),
                 "force_N": (), "gain": (2,), "stiffness": (), "damping": (), "hand_pos": (3,),
                 "q": (7,), "q_r": (7,), "force_measured_N": ()}  # fmt: skip
Result = tuple[Any, ...]  # a task's per-run result: its metrics blocks, then its series
Measured = tuple[np.ndarray, ...]  # an outer sample's readings (``ContactLoop.measure``)


class ContactTask:
    """What an experiment adds to the contact loop; the defaults: no path, no extra series."""

    name: str  # the part, e.g. "full_stack"
    part: DictConfig  # its config block
    series: dict[str, tuple[int, ...]]  # every series it records (COMMON_SERIES and its own)
    tracked: int | slice  # the joints whose tracking is recorded (F, F_hat, joint_error)
    kinds: tuple[str, ...] = ("admittance", "tracking")  # its blocks, in result order
    oriented = False  # CLIK holds the start orientation too
    friction = True  # the force on the hand includes the plugin's friction

    def scene(self, cfg: DictConfig) -> tuple[str, str, str]:
        """(scene file, keyframe, the config key that names the scene)."""
        raise NotImplementedError

    def clik_joints(self) -> list[str]:
        """The joints CLIK moves (the others are held at the start pose)."""
        return list(RIGHT_ARM)

    def inner(self, node: DictConfig, key: str, model: Any) -> Any:
        """The inner controller of config ``node``."""
        raise NotImplementedError

    def begin(self, loop: ContactLoop) -> None:
        """After the set-up: the task's own state (e.g. the pose CLIK holds into ``loop.a.p0``)."""

    def place(self, loop: ContactLoop) -> np.ndarray:
        """After settling: place the surface, set ``loop.a.u`` and ``loop.a.p_s``; returns the
        penetration (B,) [m] at the pose held."""
        raise NotImplementedError

    def path(self, k: int) -> tuple[np.ndarray, np.ndarray] | None:
        """The path's offset and rate over period k's steps, (substeps, 3) each, or None."""
        return None

    def restart_depths(self, loop: ContactLoop) -> np.ndarray:
        """x_d's value at a restart (B,) [m]."""
        return np.full(loop.n, float(self.part.depth_m))

    def sample(self, loop: ContactLoop, k: int, hand: np.ndarray) -> None:
        """Its own series of sample k (before the period's steps); ``hand`` (B, 3) [m]."""

    def first_step(self, loop: ContactLoop, k: int) -> None:
        """Its own series from the state of sample k's first physics step."""

    def checked(self, loop: ContactLoop, hand: np.ndarray) -> None:
        """Its own checks after a period (``loop.sim.kill`` the rows that fail them)."""

    def result(self, loop: ContactLoop, b: int, rows: dict[str, np.ndarray]) -> Result:
        """Run b's blocks (``kinds``) and series from its rows of every series."""
        raise NotImplementedError


class ContactLoop:
    """One stack of ``task`` over the rows of ``cfgs``.

    ``ContactLoop(task, cfgs, outer_key, inner_key, progress, nthread).run()`` runs, for every run
    of ``cfgs`` (one row each: B = 1 an MjData, B > 1 a ``mujoco.batch``), the stack
    ``cfgs[r][outer_key]`` + ``cfgs[r][inner_key]`` on the task's scene with the compliant
    environment:

    1. set-up: the physics, the sensor, the bounds, the controllers (one instance per group of equal
       configs), CLIK, the holds;
    2. settling: the inner loop holds the start pose for ``settle_s``;
    3. the task places the surface (``ContactTask.place``: the point p_s, the direction u);
    4. per outer sample k (``env.period_s``): the penetration x_k = u · (p_hand − p_s) and the
       measured force, the outer loop (``run.admittance_step.AdmittanceStep``), then the period's
       physics steps (``run.contact_step.physics_step``) toward the new x_r, then the bounds;
    5. finish: per run the task's metrics and series, or a ``run.outcome.Stopped``.

    A row that diverges is masked and stopped with what it recorded until then; the others go on, so
    each row computes what its run computes alone, to the bit. ``both_stacks`` runs the baseline
    stack and then the proposed one, the part's result per run. What differs between experiments is
    a ``ContactTask``: the scene, the surface and path, the series and the metrics.
    """

    def __init__(
        self, task: ContactTask, cfgs: Sequence[DictConfig], outer_key: str, inner_key: str,
        progress: Callable[[str], None], nthread: int = 1,
    ):  # fmt: skip
        self.task, self.cfgs, self.progress = task, cfgs, progress
        self.outer_key, self.inner_key = outer_key, inner_key
        self.cfg, self.n = cfgs[0], len(cfgs)
        keys = (outer_key, inner_key)
        other = next(pair for pair in STACKS if pair != keys)
        self.labels = [stack_group(task.name, c, keys, other) for c in cfgs]
        self._physics(nthread)
        self._timing()
        self._controllers()
        self._buffers()
        task.begin(self)

    def _physics(self, nthread: int) -> None:
        cfg, env = self.cfg, self.cfg.env
        file, keyframe, key = self.task.scene(cfg)
        model = self.model = load_model(
            scene_path(file), plugin_config=plugin_config(env), timestep=cfg.scene.timestep_s
        )
        sim = self.sim = physics(model, self.n, RIGHT_ARM, nthread)
        if not sim.has_contact:
            raise ConfigError(
                f"{key}={file!r} is invalid for {self.task.name}: "
                "allowed is a scene with the contact plugin"
            )
        sim.qvel_limit = float(cfg.scene.max_joint_speed_rad_s)
        sim.torque_hold_s = float(cfg.bounds.torque_hold_s)
        sim.reset(keyframe)
        self.start = sim.one.data  # the start state every row shares
        self.dt, self.period = float(model.opt.timestep), float(env.period_s)
        # the controllers read the force through the sensor; the series and metrics the true one
        seeds = [int(c.seed) for c in self.cfgs]
        self.sensor = ForceSensor.from_config(cfg.sensor, self.n, seeds, self.dt)

    def _timing(self) -> None:
        """The episode's samples, the environment's sequence and gains (27), the bounds."""
        cfg, part = self.cfg, self.task.part
        self.substeps = int(round(self.period / self.dt))
        self.samples = samples = int(round(part.duration_s / self.period))
        self.settle = settle = int(round(part.settle_s / self.period))
        self.restart = restart = int(round(part.xd_restart_s / self.period))
        self.scale = float(cfg.env.force_scale)
        adm = cfg.admittance
        self.S, self.R, self.G = float(adm.S), float(adm.R), float(adm.G)
        A_all, B_all = discrete_sequence(cfg.env, settle + samples)
        self.A_e, self.B_e = A_all[settle:], B_all[settle:]  # from the outer loop's first sample
        self.gain_lqr = lqr_reference_gains(self.A_e, self.B_e, self.S, self.R, self.G)
        nominal = nominal_desired(samples, self.G, float(part.depth_m), restart)
        self.bounds = derive(
            cfg.bounds, self.A_e, self.B_e, self.gain_lqr, nominal, self.S, self.R, 0.0,
            restart, self.scale, workspace=True,
        )  # fmt: skip
        self.monitor = Monitor(self.bounds, self.n, self.S, self.R, " m").amplifying(
            self.A_e, self.B_e, restart
        )

    def env_model(self, k: int) -> tuple[np.ndarray, np.ndarray]:
        """Model (4)'s (a_k, b_k) of the outer loop's sample k."""
        return np.asarray(self.A_e[k]), np.asarray(self.B_e[k])

    def _controllers(self) -> None:
        cfgs, n, task = self.cfgs, self.n, self.task
        self.outers: list[Rows] = []
        self.inners: list[Rows] = []
        for _, rows in group_rows([key_of(c[self.outer_key]) for c in cfgs]):
            node = cfgs[int(rows[0])][self.outer_key]
            outer = instantiate(
                node, self.outer_key, env_model=self.env_model, S=self.S, R=self.R, G=self.G,
                period=self.period,
            )  # fmt: skip
            outer.reset(rows.size, [run_seeds(int(cfgs[int(r)].seed), 1)[0] for r in rows])
            self.outers.append(Rows(rows, n, outer))
        for _, rows in group_rows([key_of(c[self.inner_key]) for c in cfgs]):
            inner = task.inner(cfgs[int(rows[0])][self.inner_key], self.inner_key, self.model)
            inner.reset(rows.size, int(cfgs[int(rows[0])].seed) if rows.size == 1 else 0)
            self.inners.append(Rows(rows, n, inner))
        joints = task.clik_joints()
        self.cols = np.array([RIGHT_ARM.index(name) for name in joints])
        clik = self.clik = instantiate(
            self.cfg.clik, "clik", model=self.model, joints=joints, site="right_hand"
        )
        self.q_start = self.start.qpos[self.sim.qpos_adr].copy()
        clik.reset(np.tile(self.q_start[self.cols], (n, 1)), hold=np.tile(self.start.qpos, (n, 1)))

    def _holds(self) -> tuple[ArmHold, ArmHold | None, np.ndarray]:
        """The left arm's hold, the right arm's (its inactive joints, ``hold_others``), those."""
        hold = ArmHold(self.model, LEFT_ARM)
        hold.reset(self.start)
        active = set(self.cols.tolist())
        held = [i for i in range(len(RIGHT_ARM)) if i not in active]
        if not held or not bool(self.task.part.get("hold_others", False)):
            return hold, None, np.zeros(0, dtype=int)
        hold_right = ArmHold(self.model, tuple(RIGHT_ARM[i] for i in held))
        hold_right.reset(self.start)
        return hold, hold_right, np.array(held, dtype=int)

    def _buffers(self) -> None:
        n, task, part = self.n, self.task, self.task.part
        hold, hold_right, held = self._holds()
        self.stages = Stages(self.sim, self.clik, self.sensor, self.inners, hold, hold_right)
        self.oracle = InverseDynamics(self.model, self.sim.qpos_adr, self.sim.dof_adr)
        self.kp = np.zeros((n, 7))
        for g in self.inners:
            self.kp[g.rows] = g.ctrl.telemetry().kp
        rate = self.cfg.recorder.robot_rate_hz if self.cfg.recorder.enabled else 0
        self.poses = PoseLog(self.model, n, part.duration_s, rate)
        self.out = {name: np.zeros((n, self.samples, *s)) for name, s in task.series.items()}
        self.died_at = np.full(n, -1)  # the outer sample in which a row diverged
        self.died_poses = np.zeros(n, dtype=int)  # its poses recorded until then
        self.marked = 0  # rows dead when mark_dead last looked
        dls = self.clik.method == "dls"
        self.a = StepArrays(
            dt=self.dt, omega=float(part.smoothing_rad_s), u=np.zeros((n, 3)),
            p0=self.sim.hand_position(), x0=np.zeros(n), cols=self.cols, held=held, dls=dls,
            oriented=task.oriented, friction=task.friction,
            push=part.get("exploration", "force") == "torque",
            averaged=part.get("transitions", "sampled") == "averaged", quat=np.zeros((n, 4)),
            smooth_x=np.zeros(n), smooth_v=np.zeros(n), x_r=np.zeros(n), push_N=np.zeros(n),
            offset=None, v_path=None, record=False, p_s=np.zeros((n, 3)), sums=np.zeros((2, n)),
            held_contact=np.ones(n, dtype=bool), x_f=np.zeros(n), v_f=np.zeros(n),
            dx=np.zeros((n, 6 if task.oriented else 3)), q_r=np.tile(self.q_start, (n, 1)),
            dq_r=np.zeros((n, 7)), ddq_r=np.zeros((n, 7)), q=np.zeros((n, 7)),
            dq=np.zeros((n, 7)), F_n=np.zeros((n, 3)), F_t=np.zeros((n, 3)),
            F_e=np.zeros((n, 3)), tau=np.empty((n, 7)), ctrl=np.zeros((n, self.model.nu)),
            spent=np.zeros(n),
        )  # fmt: skip
        self.stages.prepare(self.a)  # the compiled pass, or the Python path
        # x_d's restarts ("random": depth_m |z|, z ~ N(0, 1) from each run's own stream, a child
        # of its seed apart from the controllers')
        self.restarts = [
            np.random.default_rng(child_seed(run_seeds(int(c.seed), 1)[0], 1)) for c in self.cfgs
        ]

    def mark_dead(self, k: int) -> None:
        sim = self.sim
        if sim.dead != self.marked:  # a row died since the last call
            new = (~sim.alive) & (self.died_at == -1)
            self.died_at[new], self.died_poses[new] = k, self.poses.count
            self.marked = sim.dead

    def advance(self, x_r: np.ndarray, k: int, record: bool, measured: np.ndarray | None) -> None:
        """One outer period toward x_r [m] (B,); at sample k when ``record``. ``measured``: the
        sensor's reading of its first step, taken by the outer sample (B, 3) [N]."""
        a, sim = self.a, self.sim
        a.x_r, a.record = x_r, record
        path = self.task.path(k)
        a.offset, a.v_path = (None, None) if path is None else path
        for sub in range(self.substeps):
            physics_step(a, sub, measured, self.stages)
            if record and sub == 0:
                self._first_step(k)
            if record:
                self.poses(k * self.substeps + sub, sim)
            sim.step(a.tau, a.ctrl)
            self.mark_dead(k if record else SETTLING)
            if sim.dead == self.n:
                return

    def _first_step(self, k: int) -> None:
        """The series of sample k taken at its first physics step (before it)."""
        a, sim, out, j = self.a, self.sim, self.out, self.task.tracked
        dalpha = a.ddq_r + self.kp * (a.dq_r - a.dq)
        for b in np.flatnonzero(sim.alive).tolist():
            out["F"][b, k] = self.oracle(sim.qpos[b], sim.qvel[b], dalpha[b])[j]
        for g in self.inners:
            tel = g.ctrl.telemetry()
            out["F_hat"][g.rows, k] = 0.0 if tel.estimate is None else tel.estimate[:, j]
            if tel.nodes is not None:
                out["nodes"][g.rows, k] = tel.nodes
        out["joint_error"][:, k] = a.q_r[:, j] - a.q[:, j]
        out["q_r"][:, k] = a.q_r
        out["x_f"][:, k] = a.x_f
        self.task.first_step(self, k)

    def run(self) -> list[Result | Stopped]:
        """Every run's result, or how it stopped. A config or model error is raised."""
        k = SETTLING
        try:
            with np.errstate(all="ignore"):  # dead rows may hold NaN; they are not stepped
                self.settle_arm()
                self.start_contact()
                k = 0
                for k in range(self.samples if self.sim.alive.any() else 0):
                    if not self.sample(k):
                        break
        except (ConfigError, ModelError):
            raise
        except BaseException as err:  # interrupted, or a bug: every live row stops here
            return [self._stopped(err, b, k) for b in range(self.n)]
        return [self._finish(b) for b in range(self.n)]

    def settle_arm(self) -> None:
        """The settling steps before contact (every row at rest, no force command)."""
        for _ in range(self.settle):
            self.advance(np.zeros(self.n), 0, False, None)
            if not self.sim.alive.any():
                break

    def start_contact(self) -> None:
        """The surface placed, x_r's filter at rest where CLIK holds, the outer loop started."""
        a, part = self.a, self.task.part
        self.t_start = self.sim.time
        x_home = self.x_home = self.task.place(self)
        a.x0[:] = x_home
        a.smooth_x[:], a.smooth_v[:] = x_home, 0.0  # no jump
        a.spent[:] = 0.0  # time the inner loop takes during the episode only
        self.outer_step = AdmittanceStep(part, self.outers, x_home, self.period, self.scale)
        self.x_d = np.full(self.n, float(part.depth_m))

    def measure(self) -> Measured:
        """The outer sample's readings: the plugin's sensor (B, 5), the force on the hand as the
        sensor measures it (B, 3) [N] and along u (B,) [N], the hand (B, 3) [m], x (B,) [m]."""
        a, sim = self.a, self.sim
        reading = sim.contact()  # (B, 5)
        F_true = reading[:, 0:1] * a.u
        if a.friction:
            F_true = F_true + sim.friction()
        F_meas = self.sensor.read(F_true)  # this step's reading, also the inner loop's
        # the measured force along u: f + u . (F_meas - F_true) (f itself when ideal)
        f_meas = reading[:, 0] if self.sensor.ideal else (
            reading[:, 0] + np.sum(a.u * (F_meas - F_true), axis=1)
        )  # fmt: skip
        hand = sim.hand_position()
        x = np.matmul((hand - a.p_s)[:, None, :], a.u[:, :, None])[:, 0, 0]
        return reading, F_meas, f_meas, hand, x

    def sample(self, k: int, measured: Measured | None = None) -> bool:
        """Outer sample k (its readings ``measured``, else taken now) and its period; False when
        no row is alive after it."""
        a, sim, out = self.a, self.sim, self.out
        reading, F_meas, f_meas, hand, x = self.measure() if measured is None else measured
        restarted = bool(self.restart) and k % self.restart == 0  # x_d jumped
        f_u = np.sum(a.u * F_meas, axis=1)  # the last step of the period just ended
        a.held_contact[:] &= f_u < 0.0
        means = (
            ((a.sums[0] + x) / self.substeps, (a.sums[1] + f_u) / self.substeps,
             a.held_contact.copy()) if a.averaged else None
        )  # fmt: skip
        x_r = self.outer_step(k, x, self.x_d, f_meas, sim.alive.copy(), restarted, means)
        a.sums[:], a.held_contact[:] = 0.0, True
        a.push_N[:] = self.outer_step.push_N
        out["time"][:, k], out["x"][:, k] = sim.time - self.t_start, x
        out["x_d"][:, k], out["x_r"][:, k] = self.x_d, x_r
        out["force"][:, k], out["force_N"][:, k] = reading[:, 0] / self.scale, reading[:, 0]
        out["force_measured_N"][:, k] = f_meas
        out["gain"][:, k] = self.outer_step.iota[:, 0]
        out["stiffness"][:, k], out["damping"][:, k] = reading[:, 2], reading[:, 3]
        out["hand_pos"][:, k], out["q"][:, k] = hand, sim.q()
        self.task.sample(self, k, hand)
        self.advance(np.where(sim.alive, x_r, self.x_home), k, True, F_meas)
        self.task.checked(self, hand)
        crossed = self.monitor(sim.time - self.t_start, x, out["x_d"][:, k], out["force"][:, k],
                               reading[:, 0], out["gain"][:, k], sim.alive, k)  # fmt: skip
        for b, why in crossed:
            sim.kill(b, why)
        self.mark_dead(k)
        if not sim.alive.any():
            return False
        self._next_desired(k)
        return True

    def _next_desired(self, k: int) -> None:
        """x_d of sample k + 1 (G x_d, or a restart), and the progress line."""
        if self.restart and (k + 1) % self.restart == 0:
            self.x_d = self.task.restart_depths(self)
        else:
            self.x_d = self.G * self.x_d
        if k and k % max(1, self.samples // 4) == 0:
            size = f" ({self.n} rows)" if self.n > 1 else ""
            done = float(self.sim.time.max() - self.t_start.max())
            self.progress(
                f"{self.task.name}: {self.labels[0].split('/', 1)[1]}{size} "
                f"{done:.1f}/{self.task.part.duration_s:.1f} s"
            )

    def rows_of(self, b: int) -> dict[str, np.ndarray]:
        """Run b's rows of every series."""
        return {name: values[b] for name, values in self.out.items()}

    def _stopped(self, err: BaseException, b: int, k: int) -> Stopped:
        """Run b stopped by ``err`` in sample k (SETTLING: before the contact phase)."""
        label = self.labels[b]
        if k == SETTLING:
            return Stopped(err, f"{label} (settling)")
        kept = status.rows(self.rows_of(b), k, label) | self.poses.series(b, group=label)
        return Stopped(err, label, kept, k, (k + 1) * self.period)

    def _finish(self, b: int) -> Result | Stopped:
        """Run b's result, or its divergence with the rows 0 .. k-1 of the sample k it died in."""
        if self.sim.alive[b]:
            return self.task.result(self, b, self.rows_of(b))
        label, k_b = self.labels[b], int(self.died_at[b])
        reason = located(self.sim.reasons[b], label, k_b)
        if k_b == SETTLING:
            return diverged(reason, f"{label} (settling)")
        kept = status.rows(self.rows_of(b), k_b, label)
        kept |= self.poses.series(b, int(self.died_poses[b]), label)
        return diverged(reason, label, series=kept, step=k_b, time_s=(k_b + 1) * self.period)

    def restart_draws(self, depth: float) -> np.ndarray:
        """depth |z| per row, z ~ N(0, 1) from each run's own restart stream."""
        return np.array([depth * abs(float(r.standard_normal())) for r in self.restarts])

    def series_of(self, b: int, rows: dict[str, np.ndarray]) -> Episode:
        """Run b's series named ``<label>/<name>``, with the LQR's gains and its poses."""
        label = self.labels[b]
        series = {f"{label}/{name}": values for name, values in rows.items()}
        series[f"{label}/gain_lqr"] = self.gain_lqr
        return series

    def poses_of(self, b: int) -> Episode:
        return self.poses.series(b, group=self.labels[b])

    def physics_path(self) -> str | None:
        """The physics step's path, "compiled" or "python" (``run.contact_step``); None with
        timings off: like the timings it tells how a run was computed, which a run in a batch
        may not share with the same run alone (the numbers are the same either way)."""
        if not self.cfg.experiment.record_timings:
            return None
        return self.stages.path

    def spent_us(self, b: int) -> float | None:
        """Run b's inner-loop time per physics step [µs] (None: timings off)."""
        if not self.cfg.experiment.record_timings:
            return None
        return 1e6 * float(self.a.spent[b]) / (self.samples * self.substeps)


PassFn = Callable[[Sequence[DictConfig], str, str], list[Any]]
Namer = Callable[[str, str, str, dict[str, Any]], dict[str, Any]]  # (kind, outer, inner, block)


def both_stacks(
    name: str, cfgs: Sequence[DictConfig], kinds: Sequence[str], one_pass: PassFn, namer: Namer
) -> list[Any]:
    """The baseline stack and then the proposed one for every run: per run ({name: ...} metrics
    block, episode), or how it stopped (``Stopped``), with the finished
    stack's blocks and series. A run stopped in the baseline does not run the proposed stack."""
    n = len(cfgs)
    kept: list[dict[str, dict[str, Any]]] = [{kind: {} for kind in kinds} for _ in range(n)]
    episodes: list[Episode] = [{} for _ in range(n)]
    blocks: list[dict[str, Any]] = []
    for c, blocks_r in zip(cfgs, kept, strict=True):
        block: dict[str, Any] = {name: dict(blocks_r)}
        if c.experiment.name == name:
            block |= {"admittance": blocks_r["admittance"], "tracking": blocks_r["tracking"]}
        blocks.append(block)
    outcomes: list[Any] = [None] * n
    going = list(range(n))
    for outer_key, inner_key in STACKS:
        if not going:
            break
        done = one_pass([cfgs[r] for r in going], outer_key, inner_key)
        still = []
        for r, res in zip(going, done, strict=True):
            if isinstance(res, Stopped):  # the stacks after it never run
                earlier = episodes[r]
                outcomes[r] = res.after(earlier, blocks[r] if earlier else None)
                continue
            outer, inner = str(cfgs[r][outer_key].name), str(cfgs[r][inner_key].name)
            role = ROLE_OF_KEY[outer_key]
            for kind, value in zip(kinds, res[:-1], strict=True):
                kept[r][kind][role] = namer(kind, outer, inner, value)
            episodes[r].update(res[-1])
            still.append(r)
        going = still
    for r in going:
        outcomes[r] = (blocks[r], episodes[r])
    return outcomes
