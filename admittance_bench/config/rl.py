"""Schema of ``rl``, the settings of ``experiment=train_rl`` (``run.train_rl``): present only in
that experiment's config, so the other experiments' configs (and their hashes) are unchanged."""

from __future__ import annotations

from dataclasses import dataclass, field


@dataclass
class RLSchema:
    algo: str = "sac"  # sac | ppo (skrl, JAX backend)
    total_steps: int = 20000  # the budget: environment steps of training
    # what it trains on: admittance (Admittance-v0, the model level) or contact (Contact-v0 with
    # action="admittance": the full loop in MuJoCo, the agent as its outer loop; rl/contact_env.py)
    task: str = "admittance"
    # Admittance-v0's options: what the policy observes, how a training episode runs
    observe: str = "none"  # none | phase | transitions
    history: int = 2  # transitions observed (observe=transitions)
    episode_samples: int = 500  # steps per training episode (5 s at T = 0.01 s)
    start: str = "random"  # each training episode starts at a random phase of eq. (76)
    action_scale: float = 4.0  # f = action_scale a, a in [-1, 1] [normalized force units]
    reward_scale: float = 1.0  # reward = -reward_scale S (x - x_d)^2 + R f^2
    # the learning curve: the greedy policy every eval_every steps on held-out seeds, over
    # experiment.admittance's episode from k = 0, its cost (57) over the LQR oracle's
    eval_every: int = 2000
    eval_seeds: list[int] = field(default_factory=lambda: [1000, 1001, 1002])
    # the agents' settings (skrl's names); the ones of the other algorithm are ignored
    discount: float = 0.98
    learning_rate: float = 1e-3
    batch_size: int = 256  # sac
    learning_starts: int = 500  # sac: uniform random actions, no update, before this step
    # ppo: steps per update. skrl compiles its advantage estimate unrolled over the rollout, so
    # the first update's compilation grows with it (minutes for 1000 steps on a busy 2-core machine)
    rollouts: int = 250
    learning_epochs: int = 10  # ppo
    mini_batches: int = 5  # ppo
