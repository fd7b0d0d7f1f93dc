"""Where the project's ``config/`` folder is, and reading it.

Finding the folder is the application's job, not the simulator's: ``simcore.load_config(folder)``
takes the folder this module found. The order: the caller's argument, ``$HAND_GRIP_CONFIG_DIR``
(``scripts/env.sh`` sets it to the checkout's ``config/``), the checkout this package runs from,
the checkout simcore was built from, the copy packaged with simcore.

Settings types (``SearchSettings``, ``Objective``, ``Limits``, ...) carry no numbers of their own:
:func:`exact_keys` makes a section of a YAML file give every field and nothing else, so a
deleted or misspelt key is a ``ValueError`` naming it instead of a silent built-in value.
Pure Python: no ROS, no simcore at import.
"""
from __future__ import annotations

import copy
import os
from pathlib import Path
from typing import Any, Iterable, Mapping

import yaml

ENV_VAR = "HAND_GRIP_CONFIG_DIR"
# Two files every config folder has: a folder without them is not one (a stray ``config/``).
_MARKERS = ("simulation.yaml", "hand_model.yaml")


def _candidates() -> list[Path]:
    env = os.environ.get(ENV_VAR)
    if env:
        return [Path(env)]
    here = Path(__file__).resolve()
    # a checkout: <repo>/hand_grip_node/hand_grip_node/core/config.py -> <repo>/config
    out = [here.parents[3] / "config"]
    try:
        import simcore  # noqa: PLC0415 - only to find the folders its build recorded
    except ImportError:
        return out
    package = Path(simcore.__file__).resolve().parent
    try:
        from simcore import _build_info  # noqa: PLC0415 - written by simcore's build

        out.append(Path(_build_info.SOURCE_CONFIG_DIR))
    except ImportError:
        pass
    out.append(package / "config")                     # the copy packaged at build time
    out.append(package.parents[2] / "config")          # editable simcore: <repo>/simcore/python
    return out


def resolve_config_dir(explicit: str | os.PathLike | None = None) -> Path:
    """The resolved config folder (see the module docstring for the order)."""
    if explicit is not None:
        return Path(explicit)
    tried = _candidates()
    for path in tried:
        if all((path / name).is_file() for name in _MARKERS):
            return path.resolve()
    raise FileNotFoundError(f"config folder not found (set ${ENV_VAR}); tried: "
                            + ", ".join(map(str, tried)))


_YAML_CACHE: dict = {}


def load_yaml(name: str, folder: str | os.PathLike | None = None) -> dict:
    """Load ``name`` (e.g. ``"postures.yaml"``) from the config folder.

    Parsed once per file version (path, size, modification time) and returned as a deep copy:
    a search reads three of these files, and parsing them took ~1 s of the GIL per search.
    """
    path = resolve_config_dir(folder) / name
    stat = path.stat()
    key = (str(path.resolve()), stat.st_size, stat.st_mtime_ns)
    if key not in _YAML_CACHE:
        with open(path, encoding="utf-8") as fh:
            data = yaml.safe_load(fh)
        if not isinstance(data, dict):
            raise ValueError(f"{path}: expected a mapping at the top level")
        _YAML_CACHE[key] = data
    return copy.deepcopy(_YAML_CACHE[key])


def section(data: Mapping, name: str, where: str) -> dict:
    """``data[name]`` as a dict; a missing or non-mapping section is a ValueError."""
    value = data.get(name)
    if not isinstance(value, Mapping):
        raise ValueError(f"{where}: section {name!r} missing")
    return dict(value)


def exact_keys(values: Mapping[str, Any], expected: Iterable[str], where: str) -> dict:
    """``values`` unchanged when its keys are exactly ``expected``; else a ValueError that names
    every missing and every unknown key (``where`` says which file and section)."""
    expected = set(expected)
    missing, unknown = sorted(expected - set(values)), sorted(set(values) - expected)
    problems = ([f"missing {', '.join(missing)}"] if missing else []) + \
               ([f"unknown {', '.join(unknown)}"] if unknown else [])
    if problems:
        raise ValueError(f"{where}: {'; '.join(problems)}")
    return dict(values)


def settings_values(names: Iterable[str], file: str, name: str, folder=None,
                    overrides: Mapping[str, Any] | None = None) -> dict:
    """Section ``name`` of ``file`` with exactly the keys ``names`` (a settings type's fields),
    then ``overrides`` (None values ignored); a missing, unknown or unknown-override key is a
    ValueError naming it."""
    names = list(names)
    values = exact_keys(section(load_yaml(file, folder), name, file), names, f"{file} {name}")
    overrides = {k: v for k, v in (overrides or {}).items() if v is not None}
    unknown = sorted(set(overrides) - set(names))
    if unknown:
        raise ValueError(f"unknown {name} settings: {unknown}")
    values.update(overrides)
    return values


_SIMULATOR_CONFIGS: dict = {}


def load_simulator(simulator=None):
    """``simulator`` as given, else the simcore module (imported only when a search runs, so the
    pure-Python parts work without it)."""
    if simulator is not None:
        return simulator
    import simcore  # noqa: PLC0415

    return simcore


def simulator_config(folder=None, simulator=None):
    """The simulator's config of a config folder, loaded once per process.

    Every case of a sweep or a reproduction needs the same config, and building it re-reads and
    re-validates the YAML. Keyed by the simulator and the resolved folder path, so a relative
    and an absolute name of one folder share an entry and another folder gets its own (tests
    that write a config do so in a folder of their own).
    """
    sim = load_simulator(simulator)
    root = resolve_config_dir(folder).resolve()
    key = (sim, str(root))
    if key not in _SIMULATOR_CONFIGS:
        _SIMULATOR_CONFIGS[key] = sim.load_config(root)
    return _SIMULATOR_CONFIGS[key]
