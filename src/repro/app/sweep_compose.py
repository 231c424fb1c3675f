"""A sweep's job configs composed once, not once per job.

Hydra composes every job of a multirun from scratch (``load_sweep_config``: search path,
defaults tree, merge of every file; 0.3-0.6 s a job on this machine), in the sweep process to
check the job before launching it (its basic sweeper), and again where the job runs. Composing a
thousand jobs before the first one starts takes minutes.

:class:`JobConfigs` composes once per distinct set of config-group choices (``data=realistic``,
``experiment=...``) and applies a job's value overrides (``seed=3``,
``model.covariance_type=diag``) to that composition the way Hydra applies them -- after the
defaults, in command-line order, ``OmegaConf.update(..., merge=True)`` on the struct config --
so that the job's config, and its run key (:func:`repro.run.experiment.run_key`), cost milliseconds.
Jobs of one sweep set the same keys in the same order, so each job's values are applied over the
previous job's (the last value of a key wins) instead of over a fresh copy. A job whose
overrides cannot be applied that way (``+key``, ``~key``, dict values, ``hydra.*`` keys, or any
error) is composed by Hydra in full, so its config and its errors are Hydra's own.

:class:`ComposeOnceSweeper` is Hydra's basic sweeper (same job list -- Hydra's own expansion --,
batches and ``params``) checking its jobs through :class:`JobConfigs`; ``conf/run.yaml`` selects it
(``hydra/sweeper=compose_once``; ``hydra/sweeper=basic`` is Hydra's own).
"""
from __future__ import annotations

import copy
import logging
from pathlib import Path
from typing import Any, Sequence

from hydra._internal.core_plugins.basic_sweeper import BasicSweeper
from hydra.core.override_parser.overrides_parser import OverridesParser
from hydra.core.override_parser.types import Override
from hydra.plugins.sweeper import Sweeper
from omegaconf import DictConfig, OmegaConf, open_dict, read_write

from repro.run.experiment import run_key

__all__ = ["ComposeOnceSweeper", "JobConfigs", "expand_sweep"]

log = logging.getLogger("repro.app.sweep")


def expand_sweep(arguments: Sequence[str], params: dict | None = None, *, config_loader: Any = None) -> list[list[str]]:
    """Every job's override list, in job-number order, of a basic sweep over ``params``
    (``hydra.sweeper.params``) and the command's ``arguments`` -- Hydra's basic sweeper's own
    expansion (its static ``split_arguments``), unbatched. ``config_loader`` resolves
    ``glob(...)`` sweeps over config groups."""
    args = [f"{k}={v}" for k, v in (params or {}).items()] + list(arguments)
    parser = OverridesParser.create(config_loader=config_loader)
    batches = BasicSweeper.split_arguments(parser.parse_overrides(args), None)
    return [list(job) for batch in batches for job in batch]


def _task_config(config: DictConfig) -> DictConfig:
    """What the job's task function receives: the composed config without its ``hydra`` node
    (as :func:`hydra.core.utils.run_job` makes it)."""
    task = copy.deepcopy(config)
    with read_write(task), open_dict(task):
        del task["hydra"]
    return task


class JobConfigs:
    """The task configs, settings and run keys of a sweep's jobs, from one composition per
    distinct set of config-group overrides (see the module docstring).

    ``master``: the sweep's composed config (with its ``hydra`` node, as the sweeper and the
    callbacks receive it); ``config_loader``: Hydra's (the running application's by default).
    """

    def __init__(self, master: DictConfig, config_loader: Any = None) -> None:
        if config_loader is None:
            from hydra.core.global_hydra import GlobalHydra

            config_loader = GlobalHydra.instance().config_loader()
        self._master = master
        self._loader = config_loader
        self._parser = OverridesParser.create(config_loader=config_loader)
        self._parsed: dict[str, Override] = {}
        self._is_group: dict[str, bool] = {}
        self._bases: dict[tuple[str, ...], DictConfig] = {}
        self._work: dict[tuple, DictConfig] = {}
        self.compositions = 0
        """How many times Hydra composed a config (each costs what a job's own composition does)."""

    # ------------------------------------------------------------------ public

    def config(self, overrides: Sequence[str]) -> DictConfig:
        """The job's task config. Shared with later calls: read it (or copy it) before the next."""
        cheap = self._split(overrides)
        if cheap is not None:
            groups, values = cheap
            try:
                return self._apply(groups, values)
            except Exception as exc:  # Hydra's own composition decides, and words its error
                log.debug("job config of %s composed in full (%s: %s)", list(overrides), type(exc).__name__, exc)
        return self._compose(list(overrides))

    def settings(self, overrides: Sequence[str]):
        """The job's :class:`~repro.config.RunConfig`, as the job makes it from its config."""
        return OmegaConf.to_object(self.config(overrides))

    def run_key(self, overrides: Sequence[str]) -> str:
        """The run key the job computes (:func:`repro.run.experiment.run_key` of its settings)."""
        return run_key(self.settings(overrides))

    # ------------------------------------------------------------------ internals

    def _compose(self, overrides: list[str]) -> DictConfig:
        self.compositions += 1
        return _task_config(self._loader.load_sweep_config(self._master, overrides))

    def _override(self, line: str) -> Override:
        parsed = self._parsed.get(line)
        if parsed is None:
            [parsed] = self._parser.parse_overrides([line])
            self._parsed[line] = parsed
        return parsed

    def _group(self, key: str) -> bool:
        known = self._is_group.get(key)
        if known is None:
            known = self._is_group[key] = bool(self._loader.get_group_options(key, results_filter=None))
        return known

    def _split(self, overrides: Sequence[str]) -> tuple[tuple[str, ...], list[Override]] | None:
        """(group overrides, value overrides) of a job, or None when its values cannot be applied
        over a composition (then it is composed in full). A group override is what Hydra's
        defaults list takes as one: a key naming a config group, with a non-dict value."""
        groups: list[str] = []
        values: list[Override] = []
        for line in overrides:
            o = self._override(line)
            value = o.value()
            if o.is_sweep_override():
                return None
            if not isinstance(value, dict) and self._group(o.key_or_group):
                groups.append(line)
                continue
            if (o.is_add() or o.is_delete() or o.package is not None or isinstance(value, dict)
                    or o.key_or_group == "hydra" or o.key_or_group.startswith("hydra.")):
                return None
            values.append(o)
        return tuple(groups), values

    def _apply(self, groups: tuple[str, ...], values: list[Override]) -> DictConfig:
        base = self._bases.get(groups)
        if base is None:
            base = self._bases[groups] = self._compose(list(groups))
        # Replacing a scalar or a list forgets the earlier value, so a job setting the same keys
        # as the previous one (every job of a product sweep) is applied over it.
        slot = (groups, tuple((o.key_or_group, o.is_force_add()) for o in values))
        work = self._work.pop(slot, None)
        if work is None:
            work = copy.deepcopy(base)
        for o in values:
            OmegaConf.update(work, o.key_or_group, o.value(), merge=True, force_add=o.is_force_add())
        self._work[slot] = work  # only once every value applied: a failure leaves no half-updated copy
        return work


class ComposeOnceSweeper(Sweeper):
    """Hydra's basic sweeper -- the product of the overrides and ``params``, launched in batches
    of ``max_batch_size`` (None: one batch) -- whose check that every job's config composes,
    before a batch is launched, goes through :class:`JobConfigs`: one composition per distinct
    set of config-group choices instead of one per job."""

    def __init__(self, max_batch_size: int | None = None, params: dict | None = None) -> None:
        self.max_batch_size = max_batch_size
        self.params = dict(params or {})
        self.hydra_context: Any = None
        self.config: DictConfig | None = None
        self.launcher: Any = None

    def setup(self, *, hydra_context: Any, task_function: Any, config: DictConfig) -> None:
        from hydra.core.plugins import Plugins

        self.hydra_context, self.config = hydra_context, config
        self.launcher = Plugins.instance().instantiate_launcher(hydra_context=hydra_context,
                                                                task_function=task_function, config=config)

    def sweep(self, arguments: list[str]) -> Any:
        assert self.config is not None and self.launcher is not None
        loader = self.hydra_context.config_loader
        jobs = expand_sweep(arguments, self.params, config_loader=loader)
        sweep_dir = Path(str(self.config.hydra.sweep.dir))
        sweep_dir.mkdir(parents=True, exist_ok=True)
        OmegaConf.save(self.config, sweep_dir / "multirun.yaml")  # as Hydra's basic sweeper does
        size = len(jobs) if self.max_batch_size in (None, -1) else self.max_batch_size
        if size < 1:
            raise ValueError(f"hydra.sweeper.max_batch_size: expected a positive number or null, got {size}")
        configs = JobConfigs(self.config, loader)
        returns = []
        for start in range(0, len(jobs), size):
            batch = jobs[start:start + size]
            for overrides in batch:  # a job that cannot compose stops the sweep before it launches
                configs.config(overrides)
            log.debug("checked %d job configs with %d composition(s)", len(batch), configs.compositions)
            results = self.launcher.launch(batch, initial_job_idx=start)
            for r in results:
                _ = r.return_value  # raises for a failed job, as with Hydra's basic sweeper
            returns.append(results)
        return returns
