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
