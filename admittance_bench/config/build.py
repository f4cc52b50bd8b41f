"""Controllers from their config groups: ``_target_`` instantiation plus run-time arguments.

Each group's config names the class (``_target_``) and its parameters; the experiment adds the
run-time arguments of ``admittance_bench.config.schema.RUNTIME`` that the constructor names (so a
user's controller receives, say, ``env_model`` only if it asks for it).
"""

from __future__ import annotations

import inspect
from typing import Any

import hydra.utils
from omegaconf import DictConfig, OmegaConf

from admittance_bench.errors import invalid


def instantiate(node: DictConfig, key: str, **runtime: Any) -> Any:
    """Instantiate the controller config at ``key`` (e.g. ``outer``) with its run-time arguments."""
    cls, kwargs = _arguments(node, key, runtime)
    try:
        return cls(**kwargs)
    except TypeError as err:
        raise _rejected(key, node, err) from None


def check_or_build(node: DictConfig, key: str, **runtime: Any) -> tuple[Any, dict[str, Any]]:
    """Check the controller config at ``key`` as ``instantiate`` would build it: through its
    class's ``check_parameters`` (the constructor's own checks, no instance) where the class has
    one (every built-in controller), else by building it. Returns (the controller, {}) when it
    was built, (None, the settings ``check_parameters`` returned) when it was not. A
    ``TypeError`` is worded as ``instantiate`` words the constructor's."""
    cls, kwargs = _arguments(node, key, runtime)
    check = getattr(cls, "check_parameters", None)
    if check is None:
        return instantiate(node, key, **runtime), {}
    try:
        inspect.signature(cls).bind(**kwargs)
    except TypeError as err:  # worded as the constructor's own rejection
        raise _rejected(key, node, TypeError(f"{cls.__qualname__}.__init__() {err}")) from None
    try:
        settings = check(**kwargs)
    except TypeError as err:
        raise _rejected(key, node, err) from None
    return None, settings if isinstance(settings, dict) else {}


def _rejected(key: str, node: DictConfig, err: TypeError) -> Exception:
    return invalid(
        f"{key}._target_",
        node.get("_target_"),
        "the parameters its constructor takes",
        f"rejected its parameters: {err}",
    )


def _arguments(node: DictConfig, key: str, runtime: dict[str, Any]) -> tuple[Any, dict[str, Any]]:
    """The class of the config at ``key`` and its constructor's arguments."""
    if not isinstance(node, DictConfig):
        group = {"baseline_outer": "outer", "baseline_inner": "inner"}.get(key, key)
        raise invalid(
            key,
            node,
            f"an option of the {group} group, written {group}@{key}={node} on the command line",
            "not a controller config",
        )
    target = node.get("_target_")
    if not target:
        raise invalid(f"{key}._target_", None, "a class path, e.g. mylab.MyCtrl", "missing")
    try:
        cls = hydra.utils.get_class(str(target))
    except Exception:
        raise invalid(
            f"{key}._target_", target, "an importable class path", "cannot be imported"
        ) from None
    params = inspect.signature(cls).parameters
    takes_all = any(p.kind is p.VAR_KEYWORD for p in params.values())
    extra = {k: v for k, v in runtime.items() if takes_all or k in params}
    container = OmegaConf.to_container(node, resolve=True)
    assert isinstance(container, dict)
    kwargs: dict[str, Any] = {str(k): v for k, v in container.items()}
    kwargs.pop("_target_", None)
    kwargs.pop("name", None)
    kwargs.update(extra)
    return cls, kwargs
