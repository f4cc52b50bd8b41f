# `hydra/launcher=joblib`: the runs of a multirun (-m) as local worker processes (loky).
#
# The keys are those of hydra-joblib-launcher's JobLibLauncherConf (ConfigStore
# hydra/launcher/joblib), all spelled out: a file of the same name in the app's config folder
# replaces the plugin's node rather than extending it (a `defaults: - /hydra/launcher/joblib`
# would include this file itself). tests/test_launchers.py checks the keys against the plugin's
# schema, so a typo fails there.
_target_: hydra_plugins.hydra_joblib_launcher.joblib_launcher.JoblibLauncher
n_jobs: 2                 # worker processes; -1: one per core
backend: null             # inferred from prefer/require: loky processes
prefer: processes         # each run owns its MuJoCo model and numpy state: processes, not threads
require: null
verbose: 0
timeout: null             # per task; null: none
pre_dispatch: 2*n_jobs
batch_size: auto
temp_folder: null
max_nbytes: null
mmap_mode: r
