"""Hydra instantiates launcher plugins only from classes defined in the ``hydra_plugins``
namespace: this is the project's SLURM launcher under that name (the code is
:mod:`repro.app.launcher`; conf/hydra/launcher/slurm.yaml selects it)."""
from repro.app.launcher import ResumingSlurmLauncher as _ResumingSlurmLauncher

__all__ = ["ResumingSlurmLauncher"]


class ResumingSlurmLauncher(_ResumingSlurmLauncher):
    """:class:`repro.app.launcher.ResumingSlurmLauncher`, registered with Hydra."""
