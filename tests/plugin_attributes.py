"""The contact plugin's config as a compiled model holds it, for tests that compare the plugin
with its Python twin ``EnvironmentModel``."""

from __future__ import annotations

from admittance_bench.env.compliant import CONFIG_KEYS, EnvironmentModel


def model_config(model: object, instance: int = 0) -> dict[str, str]:
    """The config attributes of a plugin instance of a compiled MjModel (unset ones omitted)."""
    nplugin = int(model.nplugin)  # type: ignore[attr-defined]
    assert 0 <= instance < nplugin, f"plugin instance {instance} of {nplugin}"
    raw = bytes(model.plugin_attr)  # type: ignore[attr-defined]
    start = int(model.plugin_attradr[instance])  # type: ignore[attr-defined]
    values = raw[start:].split(b"\x00")[: len(CONFIG_KEYS)]
    return {k: v.decode() for k, v in zip(CONFIG_KEYS, values, strict=True) if v}


def environment_of(model: object, instance: int = 0) -> EnvironmentModel:
    """The twin of plugin instance ``instance`` of a compiled ``mujoco.MjModel``."""
    return EnvironmentModel.from_config(model_config(model, instance))
