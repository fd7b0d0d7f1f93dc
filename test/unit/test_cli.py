"""`hand-grip --help` and every subcommand's --help explain their options (issue 5)."""
import subprocess
import sys

import pytest

COMMANDS = [[], ["evaluate"], ["optimise"], ["bag"], ["bag", "info"], ["bag", "play"],
            ["report"], ["demo"], ["reproduce"], ["atlas"]]


@pytest.mark.parametrize("command", COMMANDS, ids=lambda c: " ".join(c) or "hand-grip")
def test_help(command):
    out = subprocess.run([sys.executable, "-m", "hand_grip_node.app.cli", *command, "--help"],
                         capture_output=True, text=True, timeout=60)
    assert out.returncode == 0, out.stderr
    assert "usage: hand-grip" in out.stdout
    # every option has a help text (argparse prints the option, then its explanation)
    lines = [line for line in out.stdout.splitlines() if line.strip().startswith("--")]
    for line in lines:
        option = line.split()[0]
        index = out.stdout.index(line)
        assert len(out.stdout[index:index + 400].split()) > 2, f"{option} has no help"


def test_play_options_documented():
    out = subprocess.run([sys.executable, "-m", "hand_grip_node.app.cli", "bag", "play", "--help"],
                         capture_output=True, text=True, timeout=60).stdout
    for option in ("--rate", "--loop", "--topics", "--delay"):
        assert option in out
