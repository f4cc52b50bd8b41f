"""Deep RL on the model-level admittance problem: the policy checkpoint (numpy, always there) and
the trainer on skrl (``rl.skrl_agents``, the ``rl`` extra)."""
