# Hydra's run and sweep directories of every command (each primary config names its job).
# Microseconds + process id: two processes never share a directory, even when started in the
# same second (Hydra's default pattern collides there).
job:
  chdir: false
run:
  dir: outputs/${hydra.job.name}/${now:%Y-%m-%d}/${now:%H-%M-%S-%f}-${repro_pid:}
sweep:
  dir: multirun/${now:%Y-%m-%d}/${now:%H-%M-%S-%f}-${repro_pid:}
  subdir: ${hydra.job.num}
callbacks:
  preflight:
    # Checks the composed config before the run directory and .hydra/ are written
    # (src/repro/app/config_check.py): a refused value leaves nothing behind.
    _target_: repro.app.config_check.PreflightCallback
