"""The package layout (docs/design.md, "Layers"): who may import whom, and what the node, the
search and the lookup never load. Real imports in fresh interpreters, not a list of names."""
import ast
import subprocess
import sys
from pathlib import Path

import pytest
import yaml

import hand_grip_node.core
import simcore
from hand_grip_msgs.msg import GripEvaluation
from hand_grip_node.search.objective import Objective
from hand_grip_node.core.config import SettingsError
from hand_grip_node.search.optimiser import SearchSettings
from hand_grip_node.studies.sampling import SamplerSettings

PACKAGE = Path(hand_grip_node.core.__file__).resolve().parents[1]
# each layer may import only the layers before it
LAYERS = ("core", "search", "studies", "ros", "app")


def _imports(path: Path) -> set:
    """Subpackages of hand_grip_node a module imports (at the top or inside functions)."""
    module = ".".join(path.relative_to(PACKAGE.parent).with_suffix("").parts)
    package = module.rsplit(".", 1)[0] if path.name != "__init__.py" else module
    out = set()
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.ImportFrom):
            if node.level:
                base = package.split(".")[:len(package.split(".")) - node.level + 1]
                name = ".".join(base + ([node.module] if node.module else []))
            else:
                name = node.module or ""
            names = [name] + [f"{name}.{a.name}" for a in node.names]
        elif isinstance(node, ast.Import):
            names = [a.name for a in node.names]
        else:
            continue
        out.update(n.split(".")[1] for n in names
                   if n.startswith("hand_grip_node.") and n.split(".")[1] in LAYERS)
    return out


def test_every_module_lives_in_a_layer_and_imports_only_lower_ones():
    stray = [p.name for p in PACKAGE.glob("*.py") if p.name != "__init__.py"]
    assert not stray, f"modules outside the layers: {stray}"
    for layer in LAYERS:
        allowed = set(LAYERS[:LAYERS.index(layer) + 1])
        for path in (PACKAGE / layer).rglob("*.py"):
            upward = _imports(path) - allowed
            assert not upward, f"{path.relative_to(PACKAGE)} imports {sorted(upward)} ({layer} " \
                               f"may use {sorted(allowed)})"


def _loaded_after(statement: str) -> set:
    code = f"import sys; {statement}; print('\\n'.join(sorted(sys.modules)))"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert out.returncode == 0, out.stderr
    return set(out.stdout.split())


@pytest.mark.parametrize("statement, forbidden", [
    # the node process: its lookup service reads the atlas spec, never the Dask sweep
    ("import hand_grip_node.ros.node, hand_grip_node.ros.lookup_service",
     ("dask", "distributed", "hand_grip_node.studies.atlas.sweep")),
    # the search runs without ROS and without Dask
    ("import hand_grip_node.search.optimiser, hand_grip_node.search.synergies",
     ("rclpy", "dask", "distributed")),
    ("import hand_grip_node.studies.lookup", ("rclpy", "dask", "distributed")),
])
def test_import_footprint(statement, forbidden):
    loaded = _loaded_after(statement)
    assert not [name for name in forbidden if name in loaded]


def test_status_names_are_the_message_constants():
    constants = {name[len("STATUS_"):]: getattr(GripEvaluation, name)
                 for name in dir(GripEvaluation) if name.startswith("STATUS_")}
    names = [name for name, _ in sorted(constants.items(), key=lambda kv: kv[1])]
    assert sorted(constants.values()) == list(range(len(constants)))
    n = len(simcore.STATUS_NAMES)
    assert names[:n] == list(simcore.STATUS_NAMES)
    # the node's own outcomes, which no simulation produces
    assert names[n:] == ["INVALID_INPUT", "CANCELED"]


def _config_copy(tmp_path, edit):
    folder = tmp_path / "config"
    src = Path(simcore.load_config().directory)
    folder.mkdir(parents=True)
    for path in src.glob("*.yaml"):
        (folder / path.name).write_text(path.read_text())
    data = yaml.safe_load((folder / "optimiser.yaml").read_text())
    edit(data)
    (folder / "optimiser.yaml").write_text(yaml.safe_dump(data))
    return folder


def _group(data, dotted):
    for name in dotted.split("."):
        data = data[name]
    return data


@pytest.mark.parametrize("settings, section, key, field", [
    (SearchSettings, "search.cmaes", "tolfun", "cmaes.tolfun"),
    (SearchSettings, "search.placement_probe", "max_steps", "placement_probe.max_steps"),
    (SearchSettings, "search", "max_evaluations", "max_evaluations"),
    (Objective, "objective", "penalty_base", "penalty_base"),
    (SamplerSettings, "sampler", "cases", "cases")])
def test_a_missing_or_unknown_config_key_is_named(tmp_path, settings, section, key, field):
    # every settings type is loaded the same way: a key missing from or unknown to its group is
    # a SettingsError naming the group by its full name, and the file's value is the one used
    missing = _config_copy(tmp_path / "missing", lambda d: _group(d, section).pop(key))
    with pytest.raises(SettingsError, match=f"missing {key}") as error:
        settings.from_config(missing)
    assert error.value.field == section
    unknown = _config_copy(tmp_path / "unknown", lambda d: _group(d, section).update(tolfn=0.1))
    with pytest.raises(SettingsError, match="unknown tolfn"):
        settings.from_config(unknown)
    changed = _config_copy(tmp_path / "changed", lambda d: _group(d, section).update({key: 7}))
    value = settings.from_config(changed)
    for name in field.split("."):
        value = getattr(value, name)
    assert value == 7   # the file's value, no other
