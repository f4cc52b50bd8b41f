"""The checks of a config that need the model: scene file, keyframe, plugin, controllers.

``check_parts(cfg)`` loads every scene the experiment's parts use (cached), lets the contact
plugin judge the ``env`` config (the C plugin for the MuJoCo parts, its Python twin
``EnvironmentModel.from_config`` for the model-level part: same rules, same messages), and checks
every controller the parts build with the run-time arguments they will get: by its class's
``check_parameters`` where it has one (every built-in controller: none is built here), else by
constructing it. Each failure is a ``ConfigError`` of one line naming the key, the value and
what is allowed.
"""

from __future__ import annotations

import functools
import re
from typing import Any

import mujoco
import numpy as np
from omegaconf import DictConfig

from admittance_bench.assets import scene_path
from admittance_bench.config.build import check_or_build
from admittance_bench.config.experiment import start_keyframe
from admittance_bench.config.parts import PARTS
from admittance_bench.env.compliant import EnvironmentModel
from admittance_bench.env.presets import ENV_KEY, discrete_sequence, plugin_config
from admittance_bench.env.sim import CONTACT_SENSOR, load_model
from admittance_bench.errors import AdmittanceBenchError, ConfigError, ModelError, invalid
from admittance_bench.robot import RIGHT_ARM

# "config 'damping' = '-1000.0' is out of range; allowed: a number >= 0" (plugin and twin)
_PLUGIN_MESSAGE = re.compile(r"config '(\w+)' = '([^']*)' (.*?); allowed: (.*?)(?= admittance_|$)")


def _env_error(env: DictConfig, message: str) -> ConfigError:
    """A contact plugin's (or its twin's) rejection, as the ``env`` key it came from."""
    match = _PLUGIN_MESSAGE.search(message)
    if match is None:
        return invalid("env", env.get("name"), "a config the contact plugin accepts", message)
    key, raw, what, allowed = match.groups()
    env_key = ENV_KEY.get(key, key)
    return invalid(
        f"env.{env_key}", env.get(env_key, raw), allowed.strip(),
        f"the contact plugin got {key}={raw!r}: {what}",
    )  # fmt: skip


@functools.lru_cache(maxsize=16)
def _model(path: str, plugin: tuple[tuple[str, str], ...] | None, timestep: float) -> Any:
    return load_model(path, plugin_config=dict(plugin) if plugin else None, timestep=timestep)


def _scene(cfg: DictConfig, key: str, name: str, plugin: dict[str, str] | None) -> Any:
    """The compiled scene ``name`` (config key ``key``), or a ConfigError naming the key."""
    try:
        path = scene_path(str(name))
    except ModelError as err:
        raise invalid(
            key, name, "a scene file of baxter_assets or an absolute path", str(err)
        ) from None
    try:
        items = tuple(sorted(plugin.items())) if plugin is not None else None
        return _model(str(path), items, float(cfg.scene.timestep_s))
    except ModelError as err:
        if plugin is not None and _PLUGIN_MESSAGE.search(str(err)):
            raise _env_error(cfg.env, str(err)) from None
        raise invalid(key, name, "a scene that compiles", str(err)) from None


def _keyframe(model: Any, key: str, name: str) -> None:
    if mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_KEY, str(name)) < 0:
        names = [model.key(i).name for i in range(model.nkey)]
        raise invalid(key, name, f"a keyframe of the scene {names}")


def _action_shapes(ctrl: Any, settings: dict[str, Any]) -> tuple[tuple[int, ...], ...] | None:
    """The shapes of f and iota of an outer controller's action on chi (1, 2): the built
    controller's, else those of the sizes n (chi) and m (f) among the settings its class's
    ``check_parameters`` returned (None where it names none)."""
    if ctrl is not None:
        return np.shape(ctrl.act(np.zeros((1, 2)), 0)), np.shape(ctrl.admittance_gain(0))
    if {"n", "m"} <= settings.keys():
        return (1, settings["m"]), (1, settings["m"], settings["n"])
    return None


def _construct(cfg: DictConfig, key: str, **runtime: Any) -> None:
    """Check the controller at ``key`` with the arguments the run gives it: through its class's
    ``check_parameters`` where it has one (an outer one's sizes n, m among its settings), else
    built (and reset) as the run will build it; its rejection is one line."""
    if key not in cfg:
        group = {"baseline_outer": "outer", "baseline_inner": "inner"}.get(key, key)
        raise invalid(key, None, f"an option of the {group} group", "missing")
    try:
        ctrl, settings = check_or_build(cfg[key], key, **runtime)
        if ctrl is not None and hasattr(ctrl, "reset") and key != "clik":
            ctrl.reset(1, int(cfg.seed))
        if key.endswith("outer"):  # one action on chi = [x; x_d] (1, 2): f (1, 1), iota (1, 1, 2)
            shapes = _action_shapes(ctrl, settings)
            if shapes is not None and shapes != ((1, 1), (1, 1, 2)):
                raise ValueError(f"f, iota of shapes {shapes}, expected (1, 1) and (1, 1, 2)")
    except AdmittanceBenchError as err:
        own = {"baseline_outer": "outer", "baseline_inner": "inner"}.get(key)
        if own and str(err).startswith(f"{own}."):  # the class names its group's key
            raise ConfigError(key + str(err)[len(own) :]) from None
        raise
    except Exception as err:  # numpy or the constructor's own checks on a bad parameter
        text = " ".join(f"{type(err).__name__}: {err}".split())
        raise invalid(
            key, cfg[key].get("name"), "the parameters its docstring describes",
            f"{cfg[key].get('_target_')} fails with these parameters: {text}",
        ) from None  # fmt: skip


def check_parts(cfg: DictConfig) -> None:
    """Raise ``ConfigError`` if a part of ``cfg.experiment.parts`` could not start."""
    parts = [str(p) for p in cfg.experiment.get("parts", [])]
    keys = {k for p in parts for k in PARTS[p].controllers}
    uses_env = any(PARTS[p].env for p in parts)
    if uses_env:
        try:
            EnvironmentModel.from_config(plugin_config(cfg.env))
        except ConfigError as err:
            raise _env_error(cfg.env, str(err)) from None
    models = []  # the scenes the inner controllers are built on
    if "tracking" in parts:
        part = cfg.experiment.tracking
        models.append(_scene(cfg, "experiment.tracking.scene", part.scene, None))
        _keyframe(models[-1], "experiment.tracking.keyframe", part.keyframe)
    if any(PARTS[p].scene == "contact" for p in parts):
        model = _scene(cfg, "scene.file", cfg.scene.file, plugin_config(cfg.env))
        if mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SENSOR, CONTACT_SENSOR) < 0:
            raise invalid(
                "scene.file",
                cfg.scene.file,
                "a scene with the contact plugin (e.g. scene_contact.xml)",
                f"for {parts}",
            )
        _keyframe(model, "scene.keyframe", cfg.scene.keyframe)
        active = [str(a) for a in cfg.experiment.full_stack.active_joints]
        _construct(cfg, "clik", model=model, joints=active, site="right_hand",
                   dt=float(model.opt.timestep))  # fmt: skip
        models.append(model)
    if uses_env:
        A_e, B_e = discrete_sequence(cfg.env, 1)
        S, R, G = (float(cfg.admittance[k]) for k in ("S", "R", "G"))

        def env_model(k: int) -> tuple[np.ndarray, np.ndarray]:
            return np.asarray(A_e[0]), np.asarray(B_e[0])

        for key in sorted(k for k in keys if k.endswith("outer")):
            _construct(cfg, key, env_model=env_model, S=S, R=R, G=G,
                       period=float(cfg.env.period_s))  # fmt: skip
    j = RIGHT_ARM.index(str(cfg.experiment.tracking.joint))
    for model in models:
        for key in sorted(k for k in keys if k.endswith("inner")):
            _construct(cfg, key, nn_joints=[j], joints=list(RIGHT_ARM), model=model)
    for part in (p for p in parts if PARTS[p].scene == "task"):
        _check_task(cfg, part, keys)
    if "train_rl" in parts:
        from admittance_bench.rl.skrl_agents import check_config

        check_config(cfg)


def _check_task(cfg: DictConfig, part: str, keys: set[str]) -> None:
    """A seven-joint task's scene (with the contact plugin), start keyframe, CLIK and inner loops
    over the whole right arm."""
    block = cfg.experiment[part]
    model = _scene(cfg, f"experiment.{part}.scene", block.scene, plugin_config(cfg.env))
    if mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SENSOR, CONTACT_SENSOR) < 0:
        raise invalid(
            f"experiment.{part}.scene", block.scene,
            "a scene with the contact plugin (e.g. scene_press.xml)",
        )  # fmt: skip
    _keyframe(model, f"experiment.{part}.keyframe", start_keyframe(block))
    _construct(cfg, "clik", model=model, joints=list(RIGHT_ARM), site="right_hand",
               dt=float(model.opt.timestep))  # fmt: skip
    nn_joints = [RIGHT_ARM.index(str(name)) for name in block.nn_joints]
    for key in sorted(k for k in keys if k.endswith("inner")):
        _construct(cfg, key, nn_joints=nn_joints, joints=list(RIGHT_ARM), model=model,
                   networks=str(block.networks))  # fmt: skip
