"""Worker processes die with their parent (SIGKILL of a 2-worker sweep leaves no worker and no
resource tracker behind, also when the kill lands while the workers start, also by the
portable parent watch alone), and a script that sweeps at its top level without the
``__main__`` guard fails fast with an error that says what to add."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import textwrap
import time

import pytest
from screwsim import _workers
from screwsim.sweep import finished_keys

DEATH_WAIT_S = 5.0  # the children must be gone this long after the parent's SIGKILL
START_TIMEOUT_S = 60.0


def _stat(pid: int) -> list[str] | None:
    """/proc/PID/stat's fields after the command name (state first), or None."""
    try:
        with open(f"/proc/{pid}/stat") as f:
            text = f.read()
    except OSError:
        return None
    return text[text.rindex(")") + 2:].split()


def _children(ppid: int) -> dict[int, tuple[str, str]]:
    """pid -> (start time, command line) of the live processes whose parent is ``ppid``."""
    out = {}
    for name in os.listdir("/proc"):
        if not name.isdigit():
            continue
        fields = _stat(int(name))
        if fields is None or int(fields[1]) != ppid or fields[0] == "Z":
            continue
        try:
            with open(f"/proc/{name}/cmdline", "rb") as f:
                cmd = f.read().replace(b"\0", b" ").decode(errors="replace")
        except OSError:
            continue
        out[int(name)] = (fields[19], cmd)
    return out


def _alive(pid: int, start: str) -> bool:
    """Is the process ``pid`` that started at ``start`` still running (a zombie is dead; a
    pid reused by a newer process is not ours)?"""
    fields = _stat(pid)
    return fields is not None and fields[0] != "Z" and fields[19] == start


def _kill_parent_and_watch(cmd, cwd, ready, what: str) -> dict[int, float]:
    """Start ``cmd`` in a new session, wait until ``ready(children)`` (pid -> (start,
    cmdline)), SIGKILL the parent, and return pid -> seconds each child took to die (absent:
    it survived DEATH_WAIT_S). The whole process group is killed at the end, whatever
    happened."""
    p = subprocess.Popen(cmd, cwd=cwd, start_new_session=True, stdout=subprocess.DEVNULL,
                         stderr=subprocess.PIPE)
    children: dict[int, tuple[str, str]] = {}
    try:
        deadline = time.monotonic() + START_TIMEOUT_S
        while not ready(children := _children(p.pid)):
            if p.poll() is not None:
                pytest.fail(f"the parent exited ({p.returncode}) before {what}: "
                            f"{p.stderr.read().decode()[-2000:]}")
            assert time.monotonic() < deadline, f"no {what} in {START_TIMEOUT_S} s"
            time.sleep(0.01)
        os.kill(p.pid, signal.SIGKILL)
        p.wait()
        killed = time.monotonic()
        died: dict[int, float] = {}
        while len(died) < len(children) and time.monotonic() - killed < DEATH_WAIT_S:
            for pid, (start, _) in children.items():
                if pid not in died and not _alive(pid, start):
                    died[pid] = time.monotonic() - killed
            time.sleep(0.01)
        return died
    finally:
        for pid, (start, _) in children.items():  # survivors of a failed test: no orphans
            if _alive(pid, start):
                os.kill(pid, signal.SIGKILL)
        try:
            os.killpg(p.pid, signal.SIGKILL)
        except ProcessLookupError:
            pass
        p.wait()
        p.stderr.close()


def _roles(children) -> list[str]:
    return sorted("tracker" if "resource_tracker" in cmd else
                  "worker" if "spawn_main" in cmd else "other" for _, cmd in children.values())


def _assert_all_died(children, died):
    survivors = {pid: cmd[:120] for pid, (_, cmd) in children.items() if pid not in died}
    assert not survivors, f"alive {DEATH_WAIT_S} s after the parent's SIGKILL: {survivors}"


SWEEP = """
[trial]
task = "hold"
options.duration = 10.0

[sweep]
seeds = 8
workers = 2
out = "out"
"""


@pytest.mark.parametrize("when", ["starting", "running"])
def test_no_worker_or_resource_tracker_outlives_a_sweep_killed_with_sigkill(tmp_path, when):
    """'starting': killed as soon as both workers exist (they are still importing: the
    parent may die before they can ask for the death signal); 'running': once a trial is
    stored, while others run."""
    f = tmp_path / "s.toml"
    f.write_text(SWEEP)
    seen: dict[int, tuple[str, str]] = {}

    def ready(children):
        seen.clear()
        seen.update(children)
        started = _roles(children) == ["tracker", "worker", "worker"]
        if when == "starting" or not started:
            return started
        try:
            return len(finished_keys(tmp_path / "out")) >= 1
        except OSError:  # a file renamed while we list: look again
            return False

    cmd = [sys.executable, "-m", "screwsim.cli", "sweep", str(f), "--no-progress"]
    died = _kill_parent_and_watch(cmd, tmp_path, ready, "two workers and a resource tracker")
    _assert_all_died(seen, died)
    if when == "running":
        assert len(finished_keys(tmp_path / "out")) < 8, "the kill must land mid-sweep"


WATCH_ONLY = """
import concurrent.futures as cf
import multiprocessing as mp
import os
import threading
import time
from pathlib import Path

from screwsim import _workers


def watch_only(parent_pid):
    # the portable path alone: no prctl death signal
    threading.Thread(target=_workers._watch_parent, args=(parent_pid,), daemon=True).start()


def nap(marker):
    Path(marker, str(os.getpid())).touch()
    time.sleep(120)


if __name__ == "__main__":
    pool = cf.ProcessPoolExecutor(2, mp_context=mp.get_context("spawn"), initializer=watch_only,
                                  initargs=(os.getpid(),))
    futures = [pool.submit(nap, "running") for _ in range(2)]
    time.sleep(120)
"""


def test_the_portable_parent_watch_alone_ends_the_workers(tmp_path):
    script = tmp_path / "watch_only.py"
    script.write_text(WATCH_ONLY)
    (tmp_path / "running").mkdir()
    seen: dict[int, tuple[str, str]] = {}

    def ready(children):
        seen.clear()
        seen.update(children)
        return len(list((tmp_path / "running").iterdir())) == 2  # both run a task

    died = _kill_parent_and_watch([sys.executable, str(script)], tmp_path, ready,
                                  "two workers running a task")
    assert _roles(seen) == ["tracker", "worker", "worker"]
    _assert_all_died(seen, died)


SCRIPT = """
from pathlib import Path

from screwsim.config import TrialConfig
from screwsim.sweep import SweepSpec, load_results, run_sweep

spec = SweepSpec(base=TrialConfig.from_dict({"task": "hold", "options.duration": 0.05}),
                 seeds=(0, 1, 2), workers=2, out=Path(__file__).parent / "out")
"""


def _run_script(tmp_path, body: str) -> subprocess.CompletedProcess:
    script = tmp_path / "script.py"
    script.write_text(textwrap.dedent(body))
    return subprocess.run([sys.executable, str(script)], cwd=tmp_path, capture_output=True,
                          text=True, timeout=60, check=False)


def test_a_script_that_sweeps_at_top_level_without_the_guard_says_what_to_add(tmp_path):
    done = _run_script(tmp_path, SCRIPT + "run_sweep(spec)\n")
    script = tmp_path / "script.py"
    assert done.returncode == 1, done.stderr
    # each worker, importing the script, refuses to start its own sweep
    assert (f"RuntimeError: run_sweep with workers > 1 was called at the top level of the "
            f"script {script} (line 9): spawned worker processes import the script again, "
            f"which would run the call again in each of them. Put the call under "
            f'`if __name__ == "__main__":`.') in done.stderr
    # and the parent's error says so too, instead of a bare BrokenProcessPool
    last = done.stderr.strip().splitlines()[-1]
    assert last.startswith("RuntimeError: run_sweep: a worker process died before returning "
                           "a result (")
    assert last.endswith(f"The likely cause: run_sweep is called at the top level of the script "
                         f"{script} (line 9) without `if __name__ == \"__main__\":`; spawned "
                         f"worker processes import the script again, so the call must go under "
                         f"that guard.")
    assert not finished_keys(tmp_path / "out")


def test_the_same_script_with_the_guard_sweeps(tmp_path):
    done = _run_script(tmp_path, SCRIPT + textwrap.dedent("""
        if __name__ == "__main__":
            report = run_sweep(spec)
            print("complete", report.complete, len(load_results(spec.out)))
        """))
    assert done.returncode == 0, done.stderr
    assert done.stdout == "complete True 3\n"


def test_a_worker_that_dies_under_the_guard_is_not_blamed_on_the_guard(tmp_path):
    done = _run_script(tmp_path, """
        import os
        from concurrent.futures.process import BrokenProcessPool

        from screwsim import _workers


        def crash():
            os._exit(3)


        if __name__ == "__main__":
            _workers.guard_main("demo")
            with _workers.process_pool(2) as pool:
                try:
                    pool.submit(crash).result()
                except BrokenProcessPool as e:
                    print(_workers.explain_broken_pool(e, "demo"))
        """)
    assert done.returncode == 0, done.stderr
    assert done.stdout.startswith("demo: a worker process died before returning a result (")
    assert done.stdout.endswith("It was killed (out of memory, or by a signal) or crashed; its "
                                "error output, if any, is above.\n")


def test_in_the_main_process_the_guard_lets_workers_start():
    _workers.guard_main("this test")  # pytest's process: not a worker importing a script
    err = _workers.explain_broken_pool(RuntimeError("boom"), "this test")
    assert isinstance(err, RuntimeError) and "likely" not in str(err)


@pytest.mark.parametrize("workers, error, message", [
    (0, ValueError, "workers must be >= 1, got 0"),
    (2.0, TypeError, "workers must be an integer, got float"),
    (True, TypeError, "workers must be an integer, got bool"),
])
def test_a_pool_needs_a_whole_positive_number_of_workers(workers, error, message):
    with pytest.raises(error, match=f"^{message}$"):
        _workers.process_pool(workers)


RUN_TRIALS = """
import screwsim

table = screwsim.run_trials(range(3), task="hold", workers=2, duration=0.05)
print(len(table))
"""


def test_run_trials_at_the_top_level_of_a_script_says_what_to_add(tmp_path):
    done = _run_script(tmp_path, RUN_TRIALS)
    assert done.returncode == 1, done.stderr
    assert "RuntimeError: run_trials with workers > 1 was called at the top level" in done.stderr
    assert done.stderr.strip().splitlines()[-1].endswith(
        'without `if __name__ == "__main__":`; spawned worker processes import the script '
        'again, so the call must go under that guard.')
    guarded = RUN_TRIALS.replace("table =", 'if __name__ == "__main__":\n    table =') \
        .replace("\nprint(len(table))", "\n    print(len(table))")
    done = _run_script(tmp_path, guarded)
    assert done.returncode == 0 and done.stdout == "3\n", done.stderr


def test_no_worker_outlives_run_trials_killed_with_sigkill(tmp_path):
    script = tmp_path / "trials.py"
    script.write_text('import screwsim\n\nif __name__ == "__main__":\n'
                      '    screwsim.run_trials(range(6), task="hold", workers=2, duration=10.0)\n')
    seen: dict[int, tuple[str, str]] = {}

    def ready(children):
        seen.clear()
        seen.update(children)
        return _roles(children) == ["tracker", "worker", "worker"]

    died = _kill_parent_and_watch([sys.executable, str(script)], tmp_path, ready,
                                  "two workers and a resource tracker")
    _assert_all_died(seen, died)
