"""The ``admittance-bench`` command: a thin Hydra 1.3 application around ``run(cfg)``.

Everything the command does is in ``admittance_bench.run.app.run``, which tests call directly with
a composed config; this module only finds the config folder, registers the typed schemas and turns
a user error into one line on stderr and exit code 2.
"""

from __future__ import annotations

import sys
import warnings
from pathlib import Path

import hydra
from hydra.core.hydra_config import HydraConfig
from omegaconf import DictConfig

from admittance_bench.config.schema import register_schemas
from admittance_bench.errors import AdmittanceBenchError

_PKG = Path(__file__).resolve().parent


def config_dir() -> Path:
    """``configs/``: beside the package in a checkout, inside it in an installed wheel."""
    for candidate in (_PKG.parent / "configs", _PKG / "configs"):
        if (candidate / "config.yaml").is_file():
            return candidate
    raise SystemExit("admittance-bench: error: configs/config.yaml not found beside the package")


def _hydra_task(cfg: DictConfig) -> None:
    from admittance_bench.run.app import run  # imported here so `--help` stays fast

    run_dir = Path(HydraConfig.get().runtime.output_dir)
    try:
        run(cfg, run_dir)
    except AdmittanceBenchError as err:
        print(f"admittance-bench: error: {err}", file=sys.stderr)
        raise SystemExit(2) from None


def main() -> None:
    """Entry point of ``admittance-bench``."""
    register_schemas()
    # our launcher files (configs/hydra/launcher/) name the plugins' schemas on purpose
    warnings.filterwarnings(
        "ignore",
        message=r"(?s).*validated against ConfigStore schema with the same name",
        category=UserWarning,
    )
    task = hydra.main(config_path=str(config_dir()), config_name="config", version_base="1.3")
    task(_hydra_task)()


if __name__ == "__main__":
    main()
