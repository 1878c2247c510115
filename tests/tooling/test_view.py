"""screwsim view replays a trial in MuJoCo's interactive viewer: a few frames under Xvfb."""

from __future__ import annotations

import os
import shutil
import signal
import subprocess
import sys

import pytest

XVFB = shutil.which("Xvfb")


@pytest.fixture
def display():
    """A virtual X display (Xvfb picks a free number and reports it on a pipe)."""
    read, write = os.pipe()
    server = subprocess.Popen([XVFB, "-displayfd", str(write), "-screen", "0", "1024x768x24",
                               "-nolisten", "tcp"], pass_fds=(write,),
                              stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    os.close(write)
    with os.fdopen(read) as f:
        number = f.readline().strip()
    assert number, "Xvfb did not start"
    yield f":{number}"
    server.terminate()
    server.wait(timeout=10)


@pytest.mark.skipif(XVFB is None, reason="Xvfb is not installed (.ci/run installs xvfb)")
def test_view_replays_a_few_frames_in_the_viewer_under_xvfb(display):
    env = {k: v for k, v in os.environ.items() if k != "MUJOCO_GL"} | {"DISPLAY": display}
    cmd = [sys.executable, "-X", "faulthandler", "-m", "screwsim.cli", "view", "--seed", "2",
           "--set", "options.duration=0.2", "--frames", "8", "--speed", "4"]
    p = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                         env=env)
    try:
        out, err = p.communicate(timeout=60)
    except subprocess.TimeoutExpired:
        p.send_signal(signal.SIGABRT)  # faulthandler prints every thread's stack
        out, err = p.communicate()
        pytest.fail(f"screwsim view hung:\n{err[-4000:]}")
    assert p.returncode == 0, err[-2000:]
    assert "screwsim view: hold, seed 2: success; replaying 13 states" in out
    assert "shown 8 frames" in out
