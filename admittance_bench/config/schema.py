"""Typed schemas of every config group, registered in Hydra's ConfigStore so typos fail early.

A controller's schema is derived from its constructor: every parameter becomes a typed field (so
``outer.forgetting=abc`` or ``outer.forgtting=0.9`` fails while Hydra composes), except the ones
the experiment supplies at run time (``RUNTIME``: the environment model, the MuJoCo model, the
cost weights). A parameter without a default is mandatory in the group's yaml. One source of truth:
the constructor's signature.

Group files (``configs/<group>/<option>.yaml``) start from ``<option>_schema`` in their group.
"""

from __future__ import annotations

import dataclasses
import functools
import importlib
import inspect
import types
import typing
from dataclasses import dataclass, field
from typing import Any

from hydra.core.config_store import ConfigStore
from omegaconf import MISSING

from admittance_bench.config.environment import EnvSchema, SensorSchema
from admittance_bench.config.experiment import ExperimentSchema
from admittance_bench.config.rl import RLSchema

# group -> option -> the class its `_target_` names
CONTROLLERS: dict[str, dict[str, str]] = {
    "outer": {
        "critic": "admittance_bench.control.outer.CriticController",
        "critic_bank": "admittance_bench.control.outer.CriticBankController",
        "lqr": "admittance_bench.control.outer.LQRController",
        "identified": "admittance_bench.control.outer.IdentifiedController",
        "fixed": "admittance_bench.control.outer.FixedController",
        "policy": "admittance_bench.control.outer.policy.PolicyController",
    },
    "inner": {
        "rbfnn": "admittance_bench.control.rbfnn.RbfnnController",
        "prbfnn": "admittance_bench.control.prbfnn.PrbfnnController",
        "pd": "admittance_bench.control.baselines.PdGravityController",
        "computed_torque": "admittance_bench.control.baselines.ComputedTorqueController",
    },
    "clik": {
        "transpose": "admittance_bench.control.clik.Clik",
        "dls": "admittance_bench.control.clik.Clik",
    },
}


@dataclass
class AdmittanceCost:
    """Weights of the cost (53) and the desired-trajectory gain (54)."""

    S: float = 1.0
    R: float = 1.0
    G: float = 0.98


@dataclass
class SceneSchema:
    """The MuJoCo scene: a file of ``baxter_assets`` and the pose it starts from."""

    name: str = "contact"
    file: str = "scene_contact.xml"
    keyframe: str = "home"
    timestep_s: float = 0.001
    # a joint faster than this stops the run as diverged [rad/s]. The URDF's limits (1.5 rad/s
    # shoulder and elbow, 4 rad/s wrist) are not in the MJCF and learning controllers overshoot
    # them in transients (7.3 rad/s measured in experiment=full_stack), so the bound is 5 times
    # the fastest URDF limit: a run this fast has left any physical meaning
    max_joint_speed_rad_s: float = 20.0


@dataclass
class BoundsSchema:
    """When a finite run has diverged (``admittance_bench.run.bounds``); None: derived."""

    name: str = "default"
    factor: float = 100.0
    force_N: float | None = None
    position: float | None = None
    workspace_m: float = 0.5
    cost: float | None = None
    gain: float | None = None
    amplification: float | None = None
    torque_hold_s: float = 1.0


@dataclass
class RecorderSchema:
    """``rerun`` writes ``recording.rrd``; ``off`` writes none."""

    name: str = "rerun"
    enabled: bool = True
    robot_rate_hz: float = 50.0


# constructor parameters that the experiments pass at run time, per group (a user's controller
# of that group receives the same keyword arguments)
RUNTIME: dict[str, frozenset[str]] = {
    "outer": frozenset({"env_model", "S", "R", "G", "period"}),
    "inner": frozenset({"model", "joints", "nn_joints"}),
    "clik": frozenset({"model", "site", "joints", "dt"}),
}

_SIMPLE = (int, float, bool, str)


def _field_type(annotation: Any, default: Any) -> Any:
    """The OmegaConf-compatible type of a constructor parameter (Any where it has none)."""
    if isinstance(annotation, str):
        annotation = {"int": int, "float": float, "bool": bool, "str": str}.get(annotation, Any)
    if annotation in _SIMPLE:
        return annotation
    origin = typing.get_origin(annotation)
    if origin in (list, tuple, typing.Sequence) and isinstance(default, list | tuple):
        args = [a for a in typing.get_args(annotation) if a is not Ellipsis]
        inner = args[0] if args and args[0] in _SIMPLE else Any
        return list[inner]  # type: ignore[valid-type]
    if isinstance(default, bool):
        return bool
    if isinstance(default, int | float | str):
        return type(default)
    return Any


def _optional_type(annotation: Any) -> Any:
    """``Optional[T]`` for a parameter annotated ``T | None`` with T a simple type or a list of
    one (so ``inner.width=abc`` fails while composing); ``Any`` where OmegaConf cannot type T
    (arrays, callables)."""
    if typing.get_origin(annotation) not in (typing.Union, types.UnionType):
        return Any
    rest = [a for a in typing.get_args(annotation) if a is not type(None)]
    if len(rest) != 1:
        return Any
    inner = _field_type(rest[0], [])
    return Any if inner is Any else typing.Optional[inner]  # noqa: UP045 (OmegaConf's spelling)


def schema_from_target(target: str, name: str, runtime: frozenset[str] = frozenset()) -> type:
    """A dataclass with ``_target_``, ``name`` and one typed field per constructor parameter."""
    module, _, attr = target.rpartition(".")
    cls = getattr(importlib.import_module(module), attr)
    hints = typing.get_type_hints(cls.__init__) if hasattr(cls, "__init__") else {}
    fields: list[tuple[str, Any, Any]] = [
        ("_target_", str, field(default=target)),
        ("name", str, field(default=name)),
    ]
    for param in inspect.signature(cls).parameters.values():
        if param.name in runtime or param.kind in (param.VAR_POSITIONAL, param.VAR_KEYWORD):
            continue
        default = param.default
        if default is inspect.Parameter.empty:
            annotation = hints.get(param.name, param.annotation)
            fields.append((param.name, _field_type(annotation, [0.0]), field(default=MISSING)))
            continue
        if isinstance(default, tuple):
            default = list(default)
        ftype = _field_type(hints.get(param.name, param.annotation), default)
        if isinstance(default, list):
            fields.append(
                (param.name, ftype, field(default_factory=functools.partial(list, default)))
            )
        elif default is None:
            ftype = _optional_type(hints.get(param.name, param.annotation))
            fields.append((param.name, ftype, field(default=None)))
        elif isinstance(default, _SIMPLE):
            fields.append((param.name, ftype, field(default=default)))
        else:
            fields.append((param.name, Any, field(default=None)))
    return dataclasses.make_dataclass(f"{attr}Schema", fields)


def register_schemas() -> None:
    """Store every schema in Hydra's ConfigStore (idempotent)."""
    cs = ConfigStore.instance()
    cs.store(name="base_schema", node={"seed": 0, "rerun": False, "admittance": AdmittanceCost})
    # at the top level, not in the groups: a schema is not an option (`outer=critic_schema`,
    # `--help`); a group's file includes its schema as `- /<group>_schema@_here_`
    cs.store(name="scene_schema", node=SceneSchema)
    cs.store(name="recorder_schema", node=RecorderSchema)
    cs.store(name="experiment_schema", node=ExperimentSchema)
    cs.store(name="env_schema", node=EnvSchema)
    cs.store(name="sensor_schema", node=SensorSchema)
    cs.store(name="bounds_schema", node=BoundsSchema)
    cs.store(name="rl_schema", node=RLSchema)  # experiment=train_rl's settings (config/rl.py)
    for group, options in CONTROLLERS.items():
        for option, target in options.items():
            schema = schema_from_target(target, option, RUNTIME[group])
            cs.store(name=f"{group}_{option}_schema", node=schema)
