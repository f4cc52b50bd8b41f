"""What the full loop gives its learners: where the exploration enters
(``experiment.full_stack.exploration``: f*, x_r and the push against their closed forms), the
transitions they learn from (``transitions``: averaged ones obey model (4) to rounding), the
restarts of x_d (``xd_restart``), and the config's checks."""

from __future__ import annotations

import numpy as np
import pytest
from omegaconf import OmegaConf

from admittance_bench.config.experiment import FullStackPart
from admittance_bench.config.validate import validate
from admittance_bench.errors import ConfigError
from admittance_bench.run.admittance_step import AdmittanceStep
from admittance_bench.run.compose import compose_config
from admittance_bench.run.rows import Rows

IOTA = np.array([0.3, -0.4])
NOISE = np.array([[0.5, -1.0, 0.25], [-0.3, 0.8, 0.1]])  # e_k per row, normalized units


class _Noisy:
    """A fixed gain with a known exploration sequence (rows x samples)."""

    def update(self, *args: object) -> None:
        pass

    def admittance_gain(self, k: int) -> np.ndarray:
        return np.tile(IOTA, (2, 1, 1))

    def act(self, chi: np.ndarray, k: int) -> np.ndarray:
        return (chi @ IOTA + NOISE[:, k])[:, None]


def _steps(
    mode: str, greedy_after_s: float = 0.0
) -> list[tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]]:
    part = OmegaConf.structured(
        FullStackPart(exploration=mode, max_depth_m=1.0, greedy_after_s=greedy_after_s)
    )
    step = AdmittanceStep(part, [Rows(np.arange(2), 2, _Noisy())], np.zeros(2), 0.01, 1000.0)
    x, f = np.array([0.004, 0.006]), np.array([-3.0, -5.0])  # [m], [N]
    out = []
    for k in range(3):
        x_r = step(k, x, 0.02, f, np.ones(2, bool), False)
        out.append((x_r.copy(), step.x_r.copy(), step.f_star.copy(), step.push_N.copy()))
    return out


def _greedy(ell: float = 0.02) -> np.ndarray:
    chi = np.array([[0.004, 0.02], [0.006, 0.02]]) / ell
    return chi @ IOTA  # normalized units


def test_force_exploration_is_in_the_demanded_force() -> None:
    part = FullStackPart()
    f_norm = np.array([-3.0, -5.0]) / 1000.0  # [N] over force_scale
    x_r = np.zeros(2)
    for k, (returned, state, f_star, push) in enumerate(_steps("force")):
        expected_f = 0.02 * (_greedy() + NOISE[:, k])  # f* = ell (iota chi / ell + e)
        np.testing.assert_allclose(f_star, expected_f, rtol=1e-12)
        x_r = np.maximum(x_r + part.integral_gain * (f_norm - expected_f), 0.0)
        np.testing.assert_allclose(state, x_r, rtol=1e-12, atol=1e-15)
        np.testing.assert_array_equal(returned, state)
        assert not push.any()


def test_reference_exploration_moves_x_r_and_leaves_the_admittance_greedy() -> None:
    part = FullStackPart()
    f_norm = np.array([-3.0, -5.0]) / 1000.0
    x_adm = np.zeros(2)
    for k, (returned, state, f_star, push) in enumerate(_steps("reference")):
        greedy = 0.02 * _greedy()
        np.testing.assert_allclose(f_star, greedy, rtol=1e-12)
        x_adm = x_adm + part.integral_gain * (f_norm - greedy)
        np.testing.assert_allclose(state, np.maximum(x_adm, 0.0), rtol=1e-12, atol=1e-15)
        expected = np.clip(state + part.exploration_reference_m * NOISE[:, k], 0.0, 1.0)
        np.testing.assert_allclose(returned, expected, rtol=1e-12, atol=1e-15)
        assert not push.any()


def test_torque_exploration_is_a_push_in_newtons_and_x_r_stays_greedy() -> None:
    part = FullStackPart()
    for k, (returned, state, f_star, push) in enumerate(_steps("torque")):
        np.testing.assert_allclose(f_star, 0.02 * _greedy(), rtol=1e-12)
        np.testing.assert_array_equal(returned, state)
        np.testing.assert_allclose(push, part.exploration_torque_N * NOISE[:, k], rtol=1e-12)


@pytest.mark.parametrize("mode", ["force", "reference", "torque"])
def test_after_greedy_after_s_the_loop_applies_the_greedy_force(mode: str) -> None:
    """Samples 0 and 1 explore, sample 2 (t = 0.02 s at T = 0.01 s) on is greedy."""
    explored, greedy = _steps(mode), _steps(mode, greedy_after_s=0.02)
    for k in (0, 1):
        for a, b in zip(explored[k], greedy[k], strict=True):
            np.testing.assert_array_equal(a, b)
    returned, state, f_star, push = greedy[2]
    np.testing.assert_allclose(f_star, 0.02 * _greedy(), rtol=1e-12)
    np.testing.assert_array_equal(returned, state)
    assert not push.any()


def test_reference_and_force_modes_share_the_greedy_admittance_state() -> None:
    """The admittance's own x_r in reference mode is what force mode gives without noise."""
    ref = _steps("reference")
    f_norm = np.array([-3.0, -5.0]) / 1000.0
    x_adm = np.zeros(2)
    for _, state, _, _ in ref:
        x_adm = np.maximum(x_adm + 0.01 * (f_norm - 0.02 * _greedy()), 0.0)
        np.testing.assert_allclose(state, x_adm, rtol=1e-12, atol=1e-15)


@pytest.mark.parametrize(
    ("override", "key"),
    [
        ("experiment.full_stack.exploration=wrench", "exploration='wrench'"),
        ("experiment.full_stack.exploration_torque_N=-1", "exploration_torque_N=-1"),
        ("experiment.full_stack.exploration_reference_m=-0.1", "exploration_reference_m=-0.1"),
        ("experiment.full_stack.transitions=mean", "transitions='mean'"),
        ("experiment.full_stack.xd_restart=uniform", "xd_restart='uniform'"),
    ],
)
def test_bad_exploration_settings_are_one_line_config_errors(override: str, key: str) -> None:
    cfg = compose_config(["experiment=full_stack", override])
    with pytest.raises(ConfigError, match=key) as err:
        validate(cfg)
    assert "\n" not in str(err.value)


def _learned_transitions(
    monkeypatch: pytest.MonkeyPatch, transitions: str
) -> tuple[np.ndarray, np.ndarray]:
    """(residual, one-step change) of every transition the learner learned from, against the
    environment's true model (4), in the learner's scaled units."""
    from admittance_bench.control.outer.identified import IdentifiedController
    from admittance_bench.env.presets import discrete_sequence
    from admittance_bench.run.full_stack import stack_pass

    seen: list[tuple[float, float, float, int]] = []
    update = IdentifiedController.update

    def spy(self, chi, f, chi_next, k, learn=None):  # type: ignore[no-untyped-def]
        if learn is None or bool(np.asarray(learn)[0]):
            seen.append((float(chi[0, 0]), float(f[0, 0]), float(chi_next[0, 0]), int(k)))
        return update(self, chi, f, chi_next, k, learn)

    monkeypatch.setattr(IdentifiedController, "update", spy)
    cfg = compose_config([
        "experiment=full_stack", "recorder=off", "env=paper", "outer=identified",
        "inner=computed_torque", "experiment.full_stack.settle_s=0.3",
        "experiment.full_stack.duration_s=1.5", "experiment.full_stack.eval_start_s=0.5",
        f"experiment.full_stack.transitions={transitions}",
    ])  # fmt: skip
    stack_pass([cfg], "outer", "inner", lambda _: None)
    part = cfg.experiment.full_stack
    settle = int(round(part.settle_s / cfg.env.period_s))
    A_e, B_e = discrete_sequence(cfg.env, settle + int(round(part.duration_s / cfg.env.period_s)))
    x, f, x_next, k = (np.array(v) for v in zip(*seen, strict=True))
    a, b = A_e[settle + k], B_e[settle + k]
    return x_next - (a * x + b * f), x_next - x


def test_averaged_transitions_satisfy_model_4_exactly(monkeypatch: pytest.MonkeyPatch) -> None:
    """The contact holds K, C over a period, so the period's means obey (4) to rounding; the
    sample instants alone obey it only to first order in T (the hand's speed changes within
    a period)."""
    res, step = _learned_transitions(monkeypatch, "averaged")
    assert res.size > 50
    assert np.sqrt(np.mean(res**2)) < 1e-5 * np.sqrt(np.mean(step**2))
    res_s, step_s = _learned_transitions(monkeypatch, "sampled")
    assert np.sqrt(np.mean(res_s**2)) > 1e-2 * np.sqrt(np.mean(step_s**2))


def test_random_restarts_draw_each_runs_depths_from_its_own_seed() -> None:
    """x_d restarts at depth_m |z|, z from a child of the run's seed apart from the
    controller's; rows of one batch draw what their runs draw alone."""
    from admittance_bench.control.outer.seeding import child_seed, run_seeds
    from admittance_bench.run.full_stack import stack_pass

    def config(seed: int):  # type: ignore[no-untyped-def]
        return compose_config([
            "experiment=full_stack", "recorder=off", "outer=fixed", "outer.gain=[0.3,-0.4]",
            "inner=computed_torque", f"seed={seed}", "experiment.full_stack.settle_s=0.2",
            "experiment.full_stack.duration_s=0.5", "experiment.full_stack.eval_start_s=0.1",
            "experiment.full_stack.xd_restart_s=0.1", "experiment.full_stack.xd_restart=random",
        ])  # fmt: skip

    both = stack_pass([config(3), config(4)], "outer", "inner", lambda _: None)
    for seed, (_, _, series) in zip((3, 4), both, strict=True):
        x_d = series["full_stack/fixed+computed_torque/x_d"]
        rng = np.random.default_rng(child_seed(run_seeds(seed, 1)[0], 1))
        depths = [0.02 * abs(rng.standard_normal()) for _ in range(4)]
        np.testing.assert_array_equal(x_d[[10, 20, 30, 40]], depths)
        assert x_d[0] == 0.02  # the episode starts at depth_m
        G = float(config(seed).admittance.G)
        assert x_d[11] == G * x_d[10]  # (54) between the restarts
    ((_, _, alone),) = stack_pass([config(4)], "outer", "inner", lambda _: None)
    np.testing.assert_array_equal(
        alone["full_stack/fixed+computed_torque/x_d"],
        both[1][2]["full_stack/fixed+computed_torque/x_d"],
    )
