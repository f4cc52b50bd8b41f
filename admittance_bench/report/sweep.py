"""What a sweep varied: the config keys whose values differ between groups of runs.

A config node that names itself (``outer: {name: critic, ...}``, ``env``, ``sensor``) counts as
one key, ``outer=critic``, when its name differs between groups; one of its fields counts
(``outer.forgetting=0.9``) when it differs between groups that share the node's name. Every
other leaf counts under its dotted name (``admittance.S``). The seed and Hydra's own settings are
not part of what a group is.

The keys of the controller nodes (``outer``, ``inner`` and their baselines) say which controller
a table row is; the others (``env``, ``env.rate``, ``sensor``, ...) are the conditions the row ran
under, shown as columns.
"""

from __future__ import annotations

import json
from collections.abc import Iterable, Mapping, Sequence
from typing import Any

CONTROLLER_NODES = {"outer": "outer", "baseline_outer": "outer",
                    "inner": "inner", "baseline_inner": "inner"}  # fmt: skip
NOT_CONFIG = frozenset({"seed", "hydra"})


def _text(value: Any) -> str:
    return value if isinstance(value, str) else json.dumps(value, sort_keys=True, default=str)


def _leaves(value: Any, name: str, out: dict[str, str]) -> None:
    if isinstance(value, Mapping) and value:
        for key, sub in value.items():
            _leaves(sub, f"{name}.{key}", out)
    else:
        out[name] = _text(value)


def flat_config(config: Mapping[str, Any]) -> dict[str, str]:
    """``{"outer": "critic", "outer.forgetting": "0.9", "admittance.S": "1.0", ...}``: a named
    node's name under the node's own key, every leaf under its dotted name (values as text)."""
    flat: dict[str, str] = {}
    for key, value in config.items():
        if key in NOT_CONFIG:
            continue
        if isinstance(value, Mapping) and "name" in value:
            flat[key] = _text(value["name"])
            for field, sub in value.items():
                if field != "name":
                    _leaves(sub, f"{key}.{field}", flat)
        else:
            _leaves(value, key, flat)
    return flat


def overrides_config(overrides: Iterable[str]) -> dict[str, str]:
    """A flat config from Hydra overrides (``env=slow`` -> ``{"env": "slow"}``), for runs whose
    folder keeps no config."""
    out = {}
    for item in overrides:
        key, sep, value = item.partition("=")
        key = key.lstrip("+~").split("@", 1)[-1] if "@" in key else key.lstrip("+~")
        if sep and key not in NOT_CONFIG and not key.startswith("hydra"):
            out[key] = value
    return out


def _node(key: str) -> str:
    return key.split(".", 1)[0]


def varying_keys(configs: list[Mapping[str, str]]) -> list[str]:
    """The keys of the flat ``configs`` whose values differ (a field of a named node only between
    configs with the same name), in order of first appearance."""
    keys: dict[str, None] = {}
    for config in configs:
        keys.update(dict.fromkeys(config))
    out = []
    for key in keys:
        node = _node(key)
        if key != node and any(node in c for c in configs):  # a field of a named node
            by_name: dict[str | None, set[str | None]] = {}
            for c in configs:
                by_name.setdefault(c.get(node), set()).add(c.get(key))
            if any(len(values) > 1 for values in by_name.values()):
                out.append(key)
        elif len({c.get(key) for c in configs}) > 1:
            out.append(key)
    return out


def controller_nodes(config: Mapping[str, str], loop: str, controller: str) -> set[str]:
    """The config nodes that configure ``controller`` of ``loop`` (``inner``, ``outer``; a stack
    ``outer+inner`` of ``task``/``board`` both of its parts)."""
    if "+" in controller:
        outer, inner = controller.split("+", 1)
        return controller_nodes(config, "outer", outer) | controller_nodes(config, "inner", inner)
    return {
        n for n, kind in CONTROLLER_NODES.items() if kind == loop and config.get(n) == controller
    }


def describe(config: Mapping[str, str], keys: Iterable[str]) -> dict[str, str]:
    """``{key: value}`` of ``keys`` in the flat ``config``; a key it lacks is "—"."""
    return {k: config.get(k, "—") for k in keys}


def label(values: Mapping[str, str]) -> str:
    """``{"env": "slow", "env.rate": "2"}`` -> ``env=slow env.rate=2``."""
    return " ".join(f"{k}={v}" for k, v in values.items())


def _override_key(item: str) -> str:
    return item.split("=", 1)[0].lstrip("+~")


def swept_keys(job_overrides: Sequence[Sequence[str]]) -> set[str]:
    """The override keys whose values differ between the jobs of a sweep (not the seed, which a
    run's header names anyway, nor Hydra's own)."""
    values: dict[str, set[str | None]] = {}
    jobs = [{_override_key(o): o for o in overrides} for overrides in job_overrides]
    for job in jobs:
        for key in job:
            values.setdefault(key, set())
    for job in jobs:
        for key in values:
            values[key].add(job.get(key))
    return {
        k for k, v in values.items() if len(v) > 1 and k != "seed" and not k.startswith("hydra")
    }


def job_label(overrides: Sequence[str], keys: set[str] | None = None) -> str:
    """The overrides of one job that name ``keys`` (when ``keys`` is None, all but the seed, the
    experiment and Hydra's own, which a run's header names or does not need): ``env=slow``."""
    if keys is None:
        kept = [o for o in overrides if _override_key(o) not in ("seed", "experiment")]
        return " ".join(o for o in kept if not _override_key(o).startswith("hydra"))
    return " ".join(o for o in overrides if _override_key(o) in keys)
