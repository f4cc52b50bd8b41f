"""The command line's plumbing around the runs: checking a command line before Hydra makes a
folder (``preflight``), the batched Hydra launcher and the checks of every launcher's config,
worker processes' signals, and the run folders' locks."""
