"""The `synthhands` dispatcher and the `hand` subcommand."""

import subprocess
import sys

import numpy as np

import handmodel as hm
from synthhands import cli


def run(*args):
    return subprocess.run([sys.executable, "-m", "synthhands", *args], capture_output=True, text=True)


def test_help_lists_only_installed_commands():
    proc = run("--help")
    assert proc.returncode == 0
    assert "hand" in proc.stdout
    for name in cli.COMMANDS:
        listed = f"  {name} " in proc.stdout
        assert listed == (name in cli.available_commands()), name


def test_unknown_command_fails():
    proc = run("no-such-command")
    assert proc.returncode == 2 and "unknown command" in proc.stderr


def test_hand_info_and_fit(tmp_path):
    assert "M0" in run("hand", "info").stdout
    # a pose sequence that moves at constant velocity (the temporal term is then exactly 0)
    ends = np.zeros((2, 26))
    ends[:, 2] = 0.5
    ends[:, 6:] = hm.sample_in_limits(np.random.default_rng(0), 2, margin=0.1)
    theta = ends[0] + np.linspace(0, 1, 5)[:, None] * (ends[1] - ends[0])
    joints = hm.forward_kinematics(theta)
    np.savez(tmp_path / "j.npz", joints=joints * 1000)
    proc = run("hand", "fit", str(tmp_path / "j.npz"), "--out", str(tmp_path / "o.npz"), "--units", "mm")
    assert proc.returncode == 0, proc.stderr
    with np.load(tmp_path / "o.npz") as out:
        np.testing.assert_allclose(out["joints"], joints, atol=1e-6)
    # metres expected but millimetres given: a clear error, no output file
    proc = run("hand", "fit", str(tmp_path / "j.npz"), "--out", str(tmp_path / "bad.npz"))
    assert proc.returncode == 2 and "illimetres" in proc.stderr
    assert not (tmp_path / "bad.npz").exists()
    assert list(tmp_path.glob("*.tmp.npz")) == []


def test_closed_pipe_ends_quietly():
    # the reader is gone before the command writes (as `synthhands --help | head -0`): no
    # traceback, and the exit code of a tool killed by SIGPIPE
    proc = subprocess.Popen(
        [sys.executable, "-m", "synthhands", "--help"], stdout=subprocess.PIPE, stderr=subprocess.PIPE
    )
    proc.stdout.close()
    err = proc.stderr.read().decode()
    assert proc.wait() == 141, err
    assert "Traceback" not in err and "BrokenPipe" not in err, err
