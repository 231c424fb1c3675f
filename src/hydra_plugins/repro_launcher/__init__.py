"""Hydra instantiates launcher and sweeper plugins only from classes defined in the
``hydra_plugins`` namespace: the project's SLURM launcher under that name (the code is
:mod:`repro.app.launcher`; conf/hydra/launcher/slurm.yaml selects it), the sweeper of
``repro run -m`` (:mod:`repro.app.sweep_compose`; conf/hydra/sweeper/compose_once.yaml), and the sweeper a
resumed sweep found complete runs with (:mod:`repro.app.sweep_resume`)."""
from typing import Any, List

from hydra.plugins.sweeper import Sweeper

from repro.app.launcher import ResumingSlurmLauncher as _ResumingSlurmLauncher
from repro.app.sweep_compose import ComposeOnceSweeper as _ComposeOnceSweeper

__all__ = ["ComposeOnceSweeper", "FinishedSweeper", "ResumingSlurmLauncher"]


class ResumingSlurmLauncher(_ResumingSlurmLauncher):
    """:class:`repro.app.launcher.ResumingSlurmLauncher`, registered with Hydra."""


class ComposeOnceSweeper(_ComposeOnceSweeper):
    """:class:`repro.app.sweep_compose.ComposeOnceSweeper`, registered with Hydra
    (conf/hydra/sweeper/compose_once.yaml)."""


class FinishedSweeper(Sweeper):
    """The sweeper of a rerun whose sweep is already complete
    (:func:`repro.app.sweep_resume.finished_sweep`): it composes and launches no job. Set by
    :class:`repro.app.sweep.SweepCallback` only, never composed from a config."""

    def setup(self, *, hydra_context: Any, task_function: Any, config: Any) -> None:
        self.config = config

    def sweep(self, arguments: List[str]) -> Any:
        return []
