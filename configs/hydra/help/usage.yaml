# `admittance-bench --help`: a short usage block; every key and its value is `--cfg job`.
app_name: ${hydra.job.name}
header: ""
footer: ""
template: |
  admittance-bench: NN-enhanced optimal admittance control of a Baxter arm in MuJoCo, the paper's
  experiments and more, each ending in a table beside the paper's numbers.

  Usage: admittance-bench [experiment=NAME] [KEY=VALUE ...]     one run
         admittance-bench -m KEY=A,B [KEY=VALUE ...]             a sweep, one run per combination
         python -m admittance_bench ...                          the same command

  Experiments: paper (the default: tracking and admittance, both tables), tracking (Sec. IV-A:
  PRBFNN vs RBFNN torque control), admittance (Sec. IV-B: critic learning vs LQR), full_stack
  (Fig. 1, everything in MuJoCo), press3d, wipe (seven-joint contact tasks), rate_map (error
  versus the environment's rate of change), benchmark (speed).

  Examples:
    admittance-bench                                          quick paper reproduction, both tables
    admittance-bench experiment=tracking inner=rbfnn seed=3   one comparison, another inner loop
    admittance-bench experiment=admittance env=constant outer.forgetting=0.99
    admittance-bench -m experiment=admittance seed=0,1,2 recorder=off
    admittance-bench-report multirun/                         mean ± std over seeds, plots

  Outputs: a run writes outputs/DATE/TIME/ (hydra.run.dir=DIR), a sweep multirun/DATE/TIME/N/
  (hydra.sweep.dir=DIR): metrics.json, table.md, trajectories.npz, recording.rrd (not with
  recorder=off; open it with `rerun`) and .hydra/ (the config). Exit code 0 all runs ok, 1 a run
  diverged or failed, 2 a bad command line (one line on stderr, nothing run).

  Config groups (GROUP=OPTION):

  $APP_CONFIG_GROUPS

  Every key with its value: admittance-bench [KEY=VALUE ...] --cfg job
  Hydra's own options: admittance-bench --hydra-help
