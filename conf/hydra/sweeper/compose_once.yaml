# The sweeper of `repro run -m`: Hydra's basic sweeper (same jobs, params, batches) that checks
# each job's config before launching from one composition per distinct set of config-group
# choices, not one per job (src/repro/app/sweep_compose.py). hydra/sweeper=basic: Hydra's own.
defaults:
  - basic
_target_: hydra_plugins.repro_launcher.ComposeOnceSweeper
