"""`make bench-full` runs about half an hour and reads the settings again for every search: it
runs on a copy of config/ taken at its start, so an edit made meanwhile neither changes its later
searches nor stops it."""
import importlib.util
import os
import shutil
from pathlib import Path

import pytest
import yaml

from hand_grip_node.core.config import ENV_VAR, SettingsError, resolve_config_dir
from hand_grip_node.search.optimiser import SearchSettings
from hand_grip_node.studies.atlas.store import config_hash

BENCH = Path(__file__).resolve().parents[2] / "hand_grip_node" / "bench" / "bench_search.py"


def _bench_module():
    spec = importlib.util.spec_from_file_location("bench_search", BENCH)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_the_search_bench_runs_on_a_copy_of_the_config_taken_at_its_start(tmp_path, monkeypatch):
    mine = tmp_path / "config"
    shutil.copytree(resolve_config_dir(), mine)
    monkeypatch.setenv(ENV_VAR, str(mine))
    budget = SearchSettings.from_config().max_evaluations
    with _bench_module().frozen_config():
        frozen = resolve_config_dir()
        assert frozen != mine and config_hash(frozen) == config_hash(mine)
        optimiser = yaml.safe_load((mine / "optimiser.yaml").read_text())
        optimiser["search"]["max_evaluations"] = 2 * budget
        optimiser["search"]["no_such_setting"] = 1          # would stop a search reading it
        (mine / "optimiser.yaml").write_text(yaml.safe_dump(optimiser))
        assert SearchSettings.from_config().max_evaluations == budget
    assert os.environ[ENV_VAR] == str(mine) and not frozen.exists()
    with pytest.raises(SettingsError, match="no_such_setting"):
        SearchSettings.from_config()
