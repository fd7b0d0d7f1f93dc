"""The one-command bootstrap (issue 2): wheel gaps bridged, second run a no-op."""
import os
import subprocess
import sys
import sysconfig
from pathlib import Path

import numpy

ROOT = Path(__file__).resolve().parents[2]
VENV = ROOT / ".venv"


def cmake_exports():
    return sorted((VENV / "share").glob("*/cmake/*.cmake"))


def test_venv_is_the_interpreter_running_the_tests():
    assert Path(sys.prefix).resolve() == VENV.resolve()


def test_no_build_machine_paths_left_in_cmake_exports():
    exports = cmake_exports()
    assert len(exports) > 50, "the ROS 2 wheels' CMake exports are missing from .venv/share"
    offenders = [str(p) for p in exports if "/opt/python/" in p.read_text(errors="replace")]
    assert offenders == []


def test_cmake_exports_name_this_interpreters_include_dirs():
    py_include = sysconfig.get_paths()["include"]
    np_include = numpy.get_include()
    texts = [p.read_text(errors="replace") for p in cmake_exports()
             if p.name.endswith("rosidl_generator_pyExport.cmake")]
    assert texts, "no rosidl_generator_py exports found"
    assert all(py_include in t and np_include in t for t in texts)
    assert Path(py_include, "Python.h").is_file()


def test_second_bootstrap_run_rebuilds_nothing():
    env = {k: v for k, v in os.environ.items() if k != "HAND_GRIP_FORCE"}
    out = subprocess.run(["bash", str(ROOT / "scripts" / "bootstrap.sh")], cwd=ROOT, env=env,
                         capture_output=True, text=True, timeout=120)
    assert out.returncode == 0, out.stderr
    lines = [l for l in out.stdout.splitlines() if l.startswith("[bootstrap]")]
    work = [l for l in lines if not (l.endswith("up to date") or "skipped" in l or "ready" in l)]
    assert work == [], f"a second run did work: {work}"
