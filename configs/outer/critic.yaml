# The paper's critic learning (Sec. III-B): Q-function value iteration with exponentially
# weighted RLS; model-free (never reads A_e, B_e).
defaults:
  - /outer_critic_schema@_here_
  - _self_
name: critic  # the other parameters are CriticController's defaults
