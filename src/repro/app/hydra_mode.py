"""One config composition per command instead of two.

Hydra 1.3's ``_run_hydra`` composes the whole config once only to read ``hydra.mode``
(``Hydra.get_mode``) and then composes it again to run. ``hydra.mode`` is ``None`` unless a
config file or an override sets it, and for ``None`` Hydra uses the command line (``-m`` or
not), so where nothing sets it the first composition -- as long as the second, half of what
composing costs every ``repro`` command (``benchmarks/config_speed.py`` prints both) -- decides
nothing. :func:`install` replaces ``get_mode`` by a check that
answers ``None`` without composing when no override names ``hydra.mode`` and no YAML file of the
config directory could set it, and otherwise asks Hydra's own ``get_mode``.

The check reads only file text, and errs towards Hydra: any file that mentions ``hydra`` and has
a ``mode:`` key anywhere makes Hydra compose as before. tests/test_cli.py holds that the
project's configs set no mode and that a config or override that does still switches the mode.
It patches a private method of Hydra (pinned in the lock file): the tests above fail, not the
users, when a Hydra upgrade changes it.
"""
from __future__ import annotations

import re
from functools import lru_cache
from pathlib import Path
from typing import Any, List, Optional

__all__ = ["conf_may_set_mode", "install"]

_MODE_KEY = re.compile(r"^\s*mode\s*:", re.MULTILINE)


@lru_cache(maxsize=8)
def conf_may_set_mode(conf: str) -> bool:
    """Whether a YAML file under ``conf`` might set ``hydra.mode`` (then Hydra must compose)."""
    for path in sorted(Path(conf).rglob("*.yaml")):
        text = path.read_text(encoding="utf-8", errors="replace")
        if "hydra.mode" in text or ("hydra" in text and _MODE_KEY.search(text)):
            return True
    return False


def install(conf: Path) -> None:
    """Make Hydra skip the mode-only composition for the configs in ``conf`` (idempotent)."""
    from hydra._internal.hydra import Hydra

    if getattr(Hydra.get_mode, "_repro_conf", None) == str(conf):
        return
    composing = getattr(Hydra.get_mode, "_repro_hydra_get_mode", Hydra.get_mode)

    def get_mode(self, config_name: Optional[str], overrides: List[str]) -> Any:
        if conf_may_set_mode(str(conf)) or any(o.lstrip("+~").startswith("hydra.mode") for o in overrides):
            return composing(self, config_name=config_name, overrides=overrides)
        return None

    get_mode._repro_conf = str(conf)
    get_mode._repro_hydra_get_mode = composing
    Hydra.get_mode = get_mode
