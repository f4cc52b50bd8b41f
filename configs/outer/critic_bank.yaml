# A bank of critics, one Q-function per phase of the environment's cycle, experience pooled across
# cycles (model-free: told only the period of recurrence, the default that of eq. (76) at
# env.rate). The paper's critic is outer=critic.
defaults:
  - /outer_critic_bank_schema@_here_
  - _self_
name: critic_bank
rate: ${env.rate}
