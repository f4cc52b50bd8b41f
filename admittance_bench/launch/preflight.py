"""Checking a command line before Hydra creates any folder, and Hydra's errors as one line.

``check_command_line(argv)`` reads the arguments as Hydra will (its own parser), expands a
``-m`` sweep as the basic sweeper does, composes every job's config and validates it (ranges,
scene, plugin, controllers): a mistyped value in job 97 of a sweep fails in a second, before
job 0 starts, and leaves no run folder. ``one_line(err, overrides)`` turns Hydra's and
OmegaConf's multi-line composition errors into one line naming the key, the value and what is
allowed.
"""

from __future__ import annotations

import contextlib
import io
import re
from collections.abc import Sequence
from typing import Any

from omegaconf import DictConfig
from omegaconf.errors import (
    ConfigAttributeError,
    ConfigKeyError,
    ConfigTypeError,
    ValidationError,
)

from admittance_bench.errors import ConfigError

# Hydra flags after which the command does not run the app (help, printing the config, ...)
_NOT_RUNNING = ("help", "hydra_help", "cfg", "info", "shell_completion", "experimental_rerun")
# Hydra's modes, of which one at most (Hydra raises a bare ValueError otherwise)
_MODES = ("multirun", "cfg", "info", "shell_completion")
# flags that change where the config comes from: left to Hydra (its errors are still one line)
_OTHER_SOURCE = ("config_path", "config_name", "config_dir")


def job_overrides(argv: Sequence[str]) -> list[list[str]] | None:
    """The overrides of every job ``admittance-bench argv`` runs (None: it runs none here)."""
    args = _arguments(argv)
    if args is None:
        return None
    if not args.multirun:
        return [list(args.overrides)]
    from hydra._internal.core_plugins.basic_sweeper import BasicSweeper
    from hydra.core.override_parser.overrides_parser import OverridesParser

    parsed = OverridesParser.create().parse_overrides(list(args.overrides))
    return [job for batch in BasicSweeper.split_arguments(parsed, None) for job in batch]


def _arguments(argv: Sequence[str]) -> Any:
    """Hydra's parsed command line (None: the command runs no job here)."""
    from hydra._internal.utils import get_args_parser

    printed = io.StringIO()
    try:
        with contextlib.redirect_stderr(printed):  # argparse's usage block: kept to its last line
            args = get_args_parser().parse_args(list(argv))
    except SystemExit:
        lines = [line for line in printed.getvalue().splitlines() if line.strip()]
        last = lines[-1].split("error: ", 1)[-1] if lines else "the arguments cannot be parsed"
        raise ConfigError(f"{last}; allowed is admittance-bench [-m] [key=value ...]") from None
    modes = [f"--{n}" if n != "multirun" else "-m" for n in _MODES if getattr(args, n, None)]
    if len(modes) > 1:
        raise ConfigError(
            f"{' '.join(modes)} is invalid: they exclude each other; allowed is one of "
            f"-m, --cfg, --info, --shell-completion"
        )
    if any(getattr(args, name) for name in (*_NOT_RUNNING, *_OTHER_SOURCE)):
        return None
    return args


def check_command_line(argv: Sequence[str]) -> int:
    """Compose and validate every job of the command line; returns how many were checked.

    Also checked, once for the command: the output folder (``hydra.run.dir``, or
    ``hydra.sweep.dir`` with ``-m``) can be made and written, the launcher's values and what it
    needs (``sbatch`` for SLURM), no override deletes a key the runs need (``~seed``); and for
    every job, that its preallocated series fit in the available memory (``run.resources``).

    Raises Hydra's or OmegaConf's composition errors, or ``ConfigError``. A job that differs from
    one composed before only in values (``key=value`` of keys that are not config groups) is
    that job's config with the values set as Hydra sets them (``OmegaConf.update``, merge), a
    copy in milliseconds instead of a composition of ~0.1 s; anything else, or a value that does
    not apply, is composed (and fails) as Hydra composes it.
    """
    from hydra import compose, initialize_config_dir
    from hydra.core.global_hydra import GlobalHydra
    from omegaconf import open_dict

    from admittance_bench.assets import config_dir
    from admittance_bench.config.validate import validate
    from admittance_bench.run.resources import check_memory

    args = _arguments(argv)
    jobs = job_overrides(argv)
    if not jobs or args is None:
        return 0
    with initialize_config_dir(str(config_dir()), version_base="1.3"):
        repository = GlobalHydra.instance().config_loader().repository  # type: ignore[attr-defined]
        _check_deletions(jobs[0], repository)
        try:
            hydra_cfg = compose("config", overrides=jobs[0], return_hydra_config=True)
        except ValueError as err:
            if "Config group override must be" in str(err):  # sensor=3: Hydra's own ValueError
                raise ConfigError(_group_value(jobs[0], repository)) from None
            raise
        except Exception as err:
            err.add_note("\n".join(jobs[0]))
            raise
        check_hydra(hydra_cfg, multirun=bool(args.multirun))
        global last_output_folder
        last_output_folder = output_folder(hydra_cfg, bool(args.multirun))
        # the first job is that composition without Hydra's node, as ``compose`` makes it
        # without ``return_hydra_config`` (its last step); jobs composed in full, newest first
        first = hydra_cfg
        with open_dict(first):
            del first["hydra"]
        composed: list[tuple[list[str], DictConfig]] = [(list(jobs[0]), first)]
        for i, overrides in enumerate(jobs):
            cfg = first if i == 0 else next(
                (c for base in composed if (c := _with_values(*base, overrides, repository))),
                None,
            )  # fmt: skip
            if cfg is None:
                try:
                    cfg = compose("config", overrides=overrides)
                except Exception as err:
                    err.add_note("\n".join(overrides))  # one_line finds the faulty override in it
                    raise
                composed = [(list(overrides), cfg), *composed[: _BASES - 1]]
            validate(cfg)
            check_memory(cfg)
    return len(jobs)


def output_folder(hydra_cfg: DictConfig, multirun: bool) -> tuple[str, str]:
    """(key, folder): where the command writes, ``hydra.sweep.dir`` with ``-m``."""
    from hydra.core.utils import setup_globals
    from omegaconf import OmegaConf

    setup_globals()  # the ${now:...} resolver of the default folders
    key = "hydra.sweep.dir" if multirun else "hydra.run.dir"
    return key, str(OmegaConf.select(hydra_cfg, key))


def check_hydra(hydra_cfg: DictConfig, multirun: bool) -> None:
    """The output folder is writable and the launcher's values are usable (``ConfigError``)."""
    from admittance_bench.launch.folders import check_writable
    from admittance_bench.launch.launcher_checks import check_launcher

    check_writable(*output_folder(hydra_cfg, multirun))
    if multirun:
        check_launcher(hydra_cfg)


def _check_deletions(overrides: Sequence[str], repository: Any) -> None:
    """``~key`` of a key the app's config has: every key is read by a run (or an interpolation
    of one), so deleting one only moves the error elsewhere (``~seed`` blamed the baseline)."""
    from hydra.core.override_parser.overrides_parser import OverridesParser
    from hydra.core.override_parser.types import OverrideType

    parser = OverridesParser.create()
    for item in overrides:
        try:
            override = parser.parse_override(item)
        except Exception:
            continue  # composing reports it
        key = override.key_or_group
        if override.type != OverrideType.DEL or key.startswith("hydra"):
            continue
        kind = "group" if repository.group_exists(key.replace(".", "/")) else "key"
        raise ConfigError(
            f"{item} is invalid: the runs need the {kind} {key!r}; allowed is {key}=VALUE to "
            "change it (deleting keys is not supported)"
        )


# (key, folder) of the command line checked last: the single run's folder, or the sweep's
last_output_folder: tuple[str, str] | None = None

_BASES = 8  # fully composed jobs kept as bases for the jobs that differ only in values


def _with_values(
    base_overrides: list[str], base: DictConfig, overrides: Sequence[str], repository: Any
) -> DictConfig | None:
    """``base`` (composed from ``base_overrides``) with the values of ``overrides`` where the two
    lists differ only in plain ``key=scalar`` overrides of the same keys, each the only override
    of its node; None otherwise (the job is then composed)."""
    import copy

    from hydra.core.override_parser.overrides_parser import OverridesParser
    from hydra.core.override_parser.types import OverrideType
    from omegaconf import OmegaConf

    if len(base_overrides) != len(overrides):
        return None
    changed = [i for i, (a, b) in enumerate(zip(base_overrides, overrides, strict=True)) if a != b]
    parser = OverridesParser.create()
    try:
        parsed = [parser.parse_override(o) for o in overrides]
        pairs = [(parser.parse_override(base_overrides[i]), parsed[i]) for i in changed]
    except Exception:
        return None
    keys = [o.key_or_group for o in parsed]
    for i, (a, b) in zip(changed, pairs, strict=True):
        key = b.key_or_group
        plain = b.type == OverrideType.CHANGE and b.package is None and not b.is_sweep_override()
        if not plain or a.key_or_group != key or key.startswith("hydra"):
            return None
        if repository.group_exists(key.replace(".", "/")):
            return None
        if isinstance(b.value(), dict | list):  # merged into the node: the base's keys would stay
            return None
        others = keys[:i] + keys[i + 1 :]  # another override of the same node: order matters
        if any(k == key or k.startswith(key + ".") or key.startswith(k + ".") for k in others):
            return None
    cfg = copy.deepcopy(base)
    try:
        for _, b in pairs:
            OmegaConf.update(cfg, b.key_or_group, b.value(), merge=True)
    except Exception:
        return None
    return cfg


def _override_of(key: str, overrides: Sequence[str]) -> str | None:
    for item in overrides:
        name, _, _ = item.partition("=")
        if name.lstrip("+~") == key:
            return item
    return None


def _group_value(overrides: Sequence[str], repository: Any) -> str:
    """The message for a config group given a value that is not an option name (``sensor=3``)."""
    for item in overrides:
        name, _, value = item.partition("=")
        group = name.lstrip("+~").split("@", 1)[0]
        if repository.group_exists(group):
            options = [o for o in repository.get_group_options(group) if not o.endswith("_schema")]
            if value.strip() not in options:
                return (
                    f"{item} is invalid: {group} is a config group; allowed is one of {options} "
                    f"(its keys are set one at a time, e.g. {group}.KEY=VALUE)"
                )
    return "a config group's override is invalid: allowed is one of its options by name"


def _structure_allowed(key: str, overrides: Sequence[str]) -> str:
    """What a list or a nested group ``key`` takes, from its value in the config composed without
    the override that set it, with an example override (``allowed is a list of 3 numbers, ...``)."""
    from omegaconf import ListConfig, OmegaConf

    from admittance_bench.run.compose import compose_config

    others = [o for o in overrides if o.partition("=")[0].lstrip("+~") != key]
    try:
        default = OmegaConf.select(compose_config(others), key)
    except Exception:  # the rest of the command line does not compose: no example then
        default = None
    if isinstance(default, ListConfig):
        values = list(default)
        numbers = all(isinstance(v, int | float) and not isinstance(v, bool) for v in values)
        what = (
            f"a list of {len(values)} {'numbers' if numbers else 'values'}"
            if values
            else ("a list")
        )
        example = "[" + ",".join(str(v) for v in values) + "]" if values else "[1.0,2.0]"
        return f"allowed is {what} in brackets, e.g. {key}={example} (its default)"
    if isinstance(default, DictConfig):
        leaves = [k for k in default if not isinstance(default.get(k), DictConfig | ListConfig)]
        leaf = next((str(k) for k in leaves if k not in ("_target_", "name")), None)
        if leaf is None:
            return f"allowed is a group of keys, set one at a time as {key}.KEY=VALUE"
        names = [str(k) for k in default]
        shown = ", ".join(names[:5]) + (", ..." if len(names) > 5 else "")
        return (
            f"allowed is a group of keys ({shown}), set one at a time, "
            f"e.g. {key}.{leaf}={default.get(leaf)} (its default)"
        )
    return "allowed is a list in brackets, e.g. [1.0,2.0], or a group's KEY=VALUE"


def _group_override_of(group: str, option: str, overrides: Sequence[str]) -> str | None:
    """The override as typed that chose ``option`` of ``group`` (``inner@baseline_inner=x``)."""
    for item in overrides:
        name, _, value = item.partition("=")
        if name.lstrip("+~").split("@", 1)[0] == group and value.strip() == option:
            return item
    return None


def _unparsable(overrides: Sequence[str]) -> str | None:
    """The first override that Hydra's grammar cannot parse."""
    from hydra.core.override_parser.overrides_parser import OverridesParser

    parser = OverridesParser.create()
    for item in overrides:
        try:
            parser.parse_overrides([item])
        except Exception:
            return item
    return None


def _options(message: str) -> list[str]:
    """The options listed after "Available options in 'group':" (schemas left out)."""
    block = message.split("Available options in", 1)
    if len(block) < 2:
        return []
    lines = block[1].splitlines()[1:]
    options = []
    for line in lines:
        if not line.startswith("\t"):
            break
        if not line.strip().endswith("_schema"):
            options.append(line.strip())
    return options


def one_line(err: BaseException, overrides: Sequence[str] = ()) -> str:
    """A one-line message for a composition error: key, value and what is allowed."""
    notes = getattr(err, "__notes__", None)
    if notes and not overrides:
        overrides = notes[-1].splitlines()
    cause = err.__cause__
    message = str(err)
    if type(err).__name__ == "OverrideParseException":
        bad = _unparsable(overrides)
        first = message.splitlines()[0] if message else "cannot be parsed"
        return f"{bad or 'an override'} is invalid: {first}; allowed is key=value (Hydra's grammar)"
    missing = re.search(r"Could not (?:find|load) '([^']+)'", message)
    if missing:
        path = missing.group(1)
        group, _, option = path.rpartition("/")
        options = _options(message)
        allowed = f"one of {options}" if options else f"an option of the {group} group"
        typed = _group_override_of(group, option, overrides) or f"{group}={option}"
        return f"{typed} is invalid: no such option; allowed is {allowed}"
    if type(err).__name__ == "InstantiationException" and cause is not None:
        first = str(cause).splitlines()[0] if str(cause) else type(cause).__name__
        return first if " is invalid: " in first else f"{first}; allowed is the plugin's values"
    if isinstance(cause, ConfigAttributeError | ConfigKeyError) and cause.full_key:
        key = str(cause.full_key)
        item = _override_of(key, overrides) or key
        parent, _, leaf = key.rpartition(".")
        where = f"in {parent}" if parent else "at the top level"
        return (
            f"{item} is invalid: there is no key {leaf!r} {where}; allowed are the keys the "
            f"config has (`admittance-bench --cfg job` lists them; +{key}=... adds a new one)"
        )
    structured = re.search(
        r"is not a (ListConfig|subclass of \w+)|Cannot merge", f"{message} {cause}"
    )
    if isinstance(cause, ValidationError | ConfigTypeError) and cause.full_key and structured:
        key = str(cause.full_key)
        item = _override_of(key, overrides) or key
        return f"{item} is invalid: {_structure_allowed(key, overrides)}"
    if isinstance(cause, ValidationError) and cause.full_key:
        key = str(cause.full_key)
        item = _override_of(key, overrides) or key
        kind = re.search(r"converted to (\w+)", str(cause.msg))
        allowed = (
            f"a value of type {kind.group(1).lower()}" if kind else "a value of the key's type"
        )
        first = str(cause.msg).splitlines()[0]
        return f"{item} is invalid: {first}; allowed is {allowed}"
    if "Ambiguous value for argument" in message:
        found = re.search(r"argument '([^']*)'", message)
        name = found.group(1) if found else "the override"
        return (
            f"{name} is invalid: a comma-separated value is a sweep; allowed is one value, "
            "key=[a,b] for a list, or -m (--multirun) to sweep"
        )
    lines = [line.strip() for line in message.splitlines() if line.strip()]
    lines = [line for line in lines if "HYDRA_FULL_ERROR" not in line]
    if cause is not None:
        lines += [line.strip() for line in str(cause).splitlines() if line.strip()]
    return "; ".join(lines) or type(err).__name__
