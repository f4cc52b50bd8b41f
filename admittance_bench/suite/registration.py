"""The Gymnasium ids of the suite's tasks, registered on ``import admittance_bench.suite``.

Registration names the environment by its entry point (``suite/gymnasium_env.py``), which
Gymnasium imports on the first ``gymnasium.make``: importing the suite does not import it.
"""

from __future__ import annotations

import gymnasium

NAMESPACE = "admittance_bench"
ENTRY_POINT = "admittance_bench.suite.gymnasium_env:AdmittanceBenchEnv"


def env_id(task_name: str) -> str:
    """The Gymnasium id of a suite task: ``contact_slow`` -> ``admittance_bench/ContactSlow-v0``."""
    return f"{NAMESPACE}/{''.join(part.capitalize() for part in task_name.split('_'))}-v0"


def register_all(task_names: tuple[str, ...]) -> None:
    """Register every task with Gymnasium (once: importing again changes nothing)."""
    for name in task_names:
        if env_id(name) not in gymnasium.registry:
            gymnasium.register(
                id=env_id(name),
                entry_point=ENTRY_POINT,
                kwargs={"task_name": name},
                nondeterministic=False,
            )


MODEL_LEVEL_ID = f"{NAMESPACE}/Admittance-v0"
MODEL_LEVEL_ENTRY_POINT = "admittance_bench.suite.admittance_env:AdmittanceEnv"


def register_model_level() -> None:
    """Register the model level of Sec. IV-B (``suite/admittance_env.py``), once."""
    if MODEL_LEVEL_ID not in gymnasium.registry:
        gymnasium.register(
            id=MODEL_LEVEL_ID, entry_point=MODEL_LEVEL_ENTRY_POINT, nondeterministic=False
        )
