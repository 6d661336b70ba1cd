"""A sweep's job configs, composed once per group signature (Hydra multirun).

Hydra composes every job of a multirun from its YAML files: it reads and parses them,
merges them into the structured schema and applies the job's overrides, about 0.5 s of
CPU per job on this project's config (``docs/benchmarks.md`` "The rest of the sweep").
The paper sweep's 300 jobs differ only in three group options and a seed, so most of that
work repeats. A job's config is the composition of its *signature* (the group options and
every override that is not a plain value) followed by its value overrides, applied last
by Hydra itself (``ConfigLoaderImpl._apply_overrides_to_config``). :class:`JobComposer`
composes each signature once in a process and derives every other job of that signature
from a copy of it, with the same function applying the job's value overrides and the
same bookkeeping Hydra does (``hydra.overrides.task``, ``hydra.job.override_dirname``).
``tests/test_sweep.py`` checks that the result equals Hydra's own composition.

:func:`execute_job` runs the joblib launcher's job function with the composer in place of
the loader's ``load_sweep_config``; :func:`install` puts it in the launcher (this process, whose
workers unpickle it by reference). The composed config does not change; only the time.
"""

from __future__ import annotations

import copy
from typing import Any

from omegaconf import DictConfig, OmegaConf, open_dict

#: templates kept per process (one per signature: the paper sweep has 15); cleared when full
_TEMPLATE_CAP = 64
_templates: dict[tuple, DictConfig] = {}


def _is_value_override(override, group_exists) -> bool:
    """A plain ``key=value`` assignment of a scalar, which Hydra applies after composing."""
    from hydra.core.override_parser.types import OverrideType, ValueType

    return (override.type == OverrideType.CHANGE
            and override.value_type == ValueType.ELEMENT
            and override.package is None
            and not override.is_hydra_override()
            and not group_exists(override.key_or_group)
            # a dict would merge into the template's value instead of replacing it
            and isinstance(override.value(), (str, int, float, bool, type(None))))


class JobComposer:
    """Hydra's ``load_sweep_config`` for one job, reusing a composed template per signature.

    Parameters
    ----------
    loader : hydra's ``ConfigLoaderImpl``
        The sweep's config loader (``hydra_context.config_loader``).
    """

    def __init__(self, loader) -> None:
        self.loader = loader

    def _key(self, config_name: str, parsed, values) -> tuple:
        search_path = tuple((e.provider, e.path) for e in self.loader.get_search_path().get_path())
        value_ids = {id(o) for o in values}
        signature = tuple(("value", o.key_or_group) if id(o) in value_ids else o.input_line for o in parsed)
        return (search_path, config_name, signature)

    def compose(self, master: DictConfig, sweep_overrides: list[str]) -> DictConfig:
        """The config of the job ``sweep_overrides`` of the multirun whose config is ``master``.

        Equal to ``loader.load_sweep_config(master, sweep_overrides)``. Any override that is
        not a scalar value (a group option, ``+key``, ``~key``, a dict, a ``hydra.`` key)
        is part of the signature, so it is composed by Hydra. A job whose values Hydra
        would refuse (a wrong type, an unknown key) raises Hydra's own error.
        """
        from hydra._internal.config_loader_impl import ConfigLoaderImpl, get_overrides_dirname
        from hydra.core.override_parser.overrides_parser import OverridesParser

        config_name = master.hydra.job.config_name
        lines = list(OmegaConf.to_container(master.hydra.overrides.hydra)) + list(sweep_overrides)
        parsed = OverridesParser.create().parse_overrides(overrides=lines)
        group_exists = self.loader.repository.group_exists
        values = [o for o in parsed if _is_value_override(o, group_exists)]
        key = self._key(config_name, parsed, values)
        template = _templates.get(key)
        if template is None:
            # the class's method: a job's loader has compose() installed as its own (execute_job)
            cfg = type(self.loader).load_sweep_config(self.loader, master, list(sweep_overrides))
            if len(_templates) >= _TEMPLATE_CAP:
                _templates.clear()
            _templates[key] = copy.deepcopy(cfg)
            return cfg
        cfg = copy.deepcopy(template)
        ConfigLoaderImpl._apply_overrides_to_config(values, cfg)
        task = [o for o in parsed if not o.is_hydra_override()]
        dirname = cfg.hydra.job.config.override_dirname
        with open_dict(cfg.hydra):
            cfg.hydra.overrides.task = [o.input_line for o in task]
            cfg.hydra.job.override_dirname = get_overrides_dirname(
                overrides=task, kv_sep=dirname.kv_sep, item_sep=dirname.item_sep,
                exclude_keys=dirname.exclude_keys)
        OmegaConf.copy_cache(from_config=master, to_config=cfg)
        return cfg


def execute_job(idx: int, overrides, hydra_context, config: DictConfig, task_function,
                singleton_state: dict[Any, Any]):
    """The joblib launcher's own job function, with this job's loader composing by :class:`JobComposer`."""
    from hydra_plugins.hydra_joblib_launcher import _core

    loader = hydra_context.config_loader  # unpickled for this job: the attribute dies with it
    loader.load_sweep_config = JobComposer(loader).compose
    hydras = getattr(_core, "_hydra_execute_job", _core.execute_job)  # a worker never ran install()
    return hydras(idx, overrides, hydra_context, config, task_function, singleton_state)


def install() -> None:
    """Make the joblib launcher (if installed) run :func:`execute_job`, in this process.

    Hydra has no hook for how a launcher composes a job, and a launcher of our own would
    have to be a ``hydra_plugins`` package, which an editable install does not let Hydra
    discover. The launcher looks its job function up when it launches, and its workers
    unpickle it by name, so they import this module and run it too.
    """
    try:
        from hydra_plugins.hydra_joblib_launcher import _core
    except ImportError:  # another launcher: Hydra's own composition
        return
    if _core.execute_job is not execute_job:
        _core._hydra_execute_job = _core.execute_job
        _core.execute_job = execute_job
