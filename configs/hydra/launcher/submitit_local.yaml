# `hydra/launcher=submitit_local`: the runs of a multirun (-m) as submitit jobs on the local machine,
# the same job files and folders as on a SLURM cluster (hydra.sweep.dir/.submitit/<job id>/).
#
# The keys are those of hydra-submitit-launcher's LocalQueueConf (ConfigStore
# hydra/launcher/submitit_local), all spelled out: a file of the same name in the app's config
# folder replaces the plugin's node rather than extending it. tests/test_launchers.py checks them
# against the plugin's schema.
_target_: hydra_plugins.hydra_submitit_launcher.submitit_launcher.LocalLauncher
submitit_folder: ${hydra.sweep.dir}/.submitit/%j
timeout_min: 60           # a paper-length full_stack run takes minutes; the job is killed after
cpus_per_task: 1          # one run is one single-threaded simulation
gpus_per_node: null
tasks_per_node: 1
mem_gb: 2
nodes: 1
name: ${hydra.job.name}
stderr_to_stdout: false
