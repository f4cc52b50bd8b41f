# admittance-bench: one run of one experiment. `admittance-bench` with no arguments runs
# experiment=paper. Every key is typed by a schema (admittance_bench/config/) and range-checked
# before anything runs (admittance_bench/config/validate.py).
defaults:
  - base_schema
  - scene: contact
  - env: paper
  - sensor: ideal                      # the force the controllers read: exact
  - bounds: default                    # a finite run that crosses one has diverged
  - outer: critic                      # the proposed admittance adaptation
  - outer@baseline_outer: lqr          # what it is compared against
  - clik: transpose
  - inner: prbfnn                      # the proposed torque loop
  - inner@baseline_inner: rbfnn        # what it is compared against
  - recorder: rerun
  - experiment: paper
  - _self_
  # no job log file: a run folder holds .hydra/ and the run's own files only (progress is stderr)
  - override hydra/job_logging: none
  # --help: a usage block with examples (configs/hydra/help/usage.yaml); --cfg job: every key
  - override hydra/help: usage
  # a multirun's runs that differ only in seed and controller parameters share a mujoco.batch;
  # the others run one by one (hydra/launcher=basic, joblib or submitit_* override it)
  - override hydra/launcher: batched

seed: 0
# a run folder whose metrics.json says ok for the same config is skipped; rerun=true runs it again
rerun: false

# cost (53) and desired trajectory (54): S = R = 1, G = 0.98 as in the paper
admittance:
  S: 1.0
  R: 1.0
  G: 0.98

hydra:
  job:
    name: admittance-bench  # the command's name in --help and in submitit's job names
    chdir: false
