"""Hydra plugin ``hydra/launcher=batched`` (``admittance_bench.launch.batched_launcher``).

Hydra instantiates launchers only from the ``hydra_plugins`` namespace package and registers the
classes it finds there, so the launcher is declared here; its ConfigStore node makes
``hydra/launcher=batched`` (with ``hydra.launcher.nthread``, ``max_batch``, ``n_jobs``) work
without a file in ``configs/hydra/launcher/``.
"""

from dataclasses import dataclass

from hydra.core.config_store import ConfigStore

# the module, not the class: Hydra lists every Launcher class in this namespace (--info)
from admittance_bench.launch import batched_launcher as _launcher


class BatchedLauncher(_launcher.BatchedLauncher):
    """``admittance_bench.launch.batched_launcher.BatchedLauncher``, where Hydra looks for it."""


@dataclass
class BatchedLauncherConf:
    _target_: str = "hydra_plugins.admittance_bench_batched.BatchedLauncher"
    nthread: int = 1  # threads of each batch's physics (0: every core)
    max_batch: int = 256  # runs per batch at most (B = 256 full-stack runs: ~0.3 GiB)
    n_jobs: int = 1  # worker processes; each batch is split into n_jobs chunks (loky)


ConfigStore.instance().store(
    group="hydra/launcher", name="batched", node=BatchedLauncherConf, provider="admittance_bench"
)
