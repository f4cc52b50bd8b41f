# `hydra/launcher=submitit_slurm`: the runs of a multirun (-m) as a SLURM job array (sbatch through
# submitit). What a lab edits: partition, account, qos (placeholders below: null lets sbatch use
# the cluster's defaults), and the setup lines that activate the environment on a compute node.
#
#   admittance-bench -m hydra/launcher=submitit_slurm hydra.launcher.partition=cpu seed=0,1,2
#
# The keys are those of hydra-submitit-launcher's SlurmQueueConf (ConfigStore
# hydra/launcher/submitit_slurm), all spelled out: a file of the same name in the app's config
# folder replaces the plugin's node rather than extending it. tests/test_launchers.py checks them
# against the plugin's schema.
_target_: hydra_plugins.hydra_submitit_launcher.submitit_launcher.SlurmLauncher
submitit_folder: ${hydra.sweep.dir}/.submitit/%j
timeout_min: 60           # per run [min]; a paper-length full_stack run takes a few minutes
cpus_per_task: 1          # one run is one single-threaded simulation
gpus_per_node: null       # no GPU: MuJoCo and the controllers run on the CPU
tasks_per_node: 1
mem_gb: 2                 # one run needs well under 1 GB; 2 GB leaves room for the recording
nodes: 1
name: ${hydra.job.name}
stderr_to_stdout: false
# SLURM specific (sbatch options); placeholders a lab sets for its cluster
partition: null           # e.g. cpu
qos: null
comment: null
constraint: null
exclude: null
gres: null
cpus_per_gpu: null
gpus_per_task: null
mem_per_gpu: null
mem_per_cpu: null
account: null             # e.g. the lab's allocation
# submitit specific
signal_delay_s: 120       # USR1 this long before the time limit
max_num_timeout: 0        # runs are not resumable from a checkpoint: no resubmission on timeout
additional_parameters: {} # other sbatch options, e.g. {mail-type: END, mail-user: you@lab.org}
array_parallelism: 256    # runs of the array at once
setup: null               # shell lines before srun, e.g. ["source ~/venvs/admittance-bench/bin/activate"]
