"""The screwsim command line: help everywhere, the commands' output, and the exit codes
(0 ok, 1 failed run, 2 bad usage or input)."""

from __future__ import annotations

import shutil
import subprocess
import sys

import imageio_ffmpeg
import pytest
from screwsim.cli import build_parser, main, paper_report

COMMANDS = ["trial", "paper", "sweep", "robustness", "bench", "validate", "view", "hold"]


def run(capsys, *argv):
    code = main(list(argv))
    out = capsys.readouterr()
    return code, out.out, out.err


@pytest.mark.parametrize("command", [None, *COMMANDS])
def test_every_command_has_help(capsys, command):
    with pytest.raises(SystemExit) as e:
        main(([command] if command else []) + ["--help"])
    assert e.value.code == 0
    assert "usage: screwsim" in capsys.readouterr().out


def test_bad_usage_exits_2(capsys):
    for argv in (["trial"], ["trial", "--seed", "-1"], ["dance"], ["paper", "--trials", "0"],
                 ["trial", "--seed", "0", "--camera", "top"]):
        with pytest.raises(SystemExit) as e:
            main(argv)
        assert e.value.code == 2
    capsys.readouterr()


def test_the_console_script_is_installed_and_exits_like_main():
    exe = shutil.which("screwsim", path=str(__import__("pathlib").Path(sys.executable).parent))
    assert exe is not None
    done = subprocess.run([exe, "trial", "--seed", "0", "--set", "scene.tilt=9"],
                          capture_output=True, text=True, check=False)
    assert done.returncode == 2
    assert done.stderr.strip().splitlines() == [
        ("screwsim trial: error: scene.tilt must be a finite number in "
         "[0.0, 0.7853981633974483], got 9.0")]


def test_a_diverged_trial_says_why(capsys):
    code, out, _ = run(capsys, "trial", "--seed", "2", "--task", "hold", "--set",
                       "scene.thread_stiffness=1e16")
    lines = out.splitlines()
    assert "  outcome     FAILED: diverged" in lines
    why = [line for line in lines if line.startswith("  why ")]
    assert len(why) == 1 and "bad qacc" in why[0] and "phase hold" in why[0]


def test_trial_prints_a_summary_and_writes_the_plot_and_video(capsys, tmp_path):
    png, mp4 = tmp_path / "t.png", tmp_path / "t.mp4"
    code, out, _ = run(capsys, "trial", "--seed", "3", "--task", "hold", "--set",
                       "options.duration=0.2", "--plot", str(png), "--video", str(mp4))
    assert code == 0
    lines = out.splitlines()
    assert lines[0].startswith("screwsim trial: task hold, seed 3")
    assert any(line.split()[:1] == ["hold"] and "duration" in line for line in lines)
    assert "  outcome     success" in lines and len(lines) < 25
    assert png.stat().st_size > 10_000
    frames, _ = imageio_ffmpeg.count_frames_and_secs(str(mp4))
    assert frames == 8  # 30 fps: ticks 0, 33, ..., 198 of 200, and the final state
    assert f"video       {mp4} (8 frames" in out


def test_trial_config_file_and_overrides(capsys, tmp_path):
    f = tmp_path / "t.toml"
    f.write_text('scene.screw.size = "M10"\nscene.tool.blade_thickness = 2.0e-3\n'
                 'options.duration = 0.05\n')
    code, out, _ = run(capsys, "trial", "--seed", "1", "--config", str(f))
    assert code == 0 and "screw       M10, pitch 1.5 mm" in out


@pytest.mark.parametrize("content, message", [
    ("scene.thread_friction = = 1\n", "malformed TOML"),
    ("scene.thread_frction = 0.1\n", "unknown key scene.thread_frction"),
    ('scene.thread_friction = "high"\n', "scene.thread_friction must be a real number, got str"),
    ("scene.thread_sections = 2.5\n", "scene.thread_sections must be an integer, got float"),
])
def test_a_bad_config_file_is_one_line_naming_the_key_and_exit_2(capsys, tmp_path, content,
                                                                 message):
    f = tmp_path / "bad.toml"
    f.write_text(content)
    for argv in (["trial", "--seed", "0", "--config", str(f)],
                 ["sweep", str(_as_sweep(tmp_path, content))]):
        code, out, err = run(capsys, *argv)
        assert code == 2
        if argv[0] == "trial":  # nothing runs; a sweep has printed its header first
            assert out == ""
        assert len(err.strip().splitlines()) == 1 and message in err


def _as_sweep(tmp_path, trial_content):
    f = tmp_path / "sweep.toml"
    f.write_text("[trial]\n" + trial_content + "[sweep]\nseeds = 1\n")
    return f


def test_sweep_runs_resumes_and_reports(capsys, tmp_path):
    f = tmp_path / "s.toml"
    f.write_text('[trial]\noptions.duration = 0.05\n[sweep]\nseeds = 2\nworkers = 1\n'
                 '[sweep.grid]\nscene.tilt = [0.2, 0.3]\n')
    code, out, _ = run(capsys, "sweep", str(f), "--dry-run")
    assert code == 0 and "2 point(s) x 2 seed(s) = 4 trials" in out and "scene.tilt = 0.3" in out
    assert not (tmp_path / "s_results").exists()
    code, out, _ = run(capsys, "sweep", str(f), "--no-progress")
    assert code == 0 and "ran 4, skipped 0" in out and "complete: 4 rows" in out
    code, out, _ = run(capsys, "sweep", str(f), "--no-progress", "--out", str(tmp_path / "o"))
    assert code == 0 and "ran 4, skipped 0" in out
    code, out, _ = run(capsys, "sweep", str(f), "--no-progress")
    assert code == 0 and "ran 0, skipped 4" in out


def test_a_sweep_whose_dataset_is_locked_exits_1_and_an_unwritable_plot_too(capsys, tmp_path):
    import fcntl

    f = tmp_path / "s.toml"
    f.write_text('[trial]\noptions.duration = 0.05\n[sweep]\nseeds = 1\nworkers = 1\n')
    (tmp_path / "s_results").mkdir()
    with open(tmp_path / "s_results" / ".lock", "w") as lock:
        fcntl.flock(lock, fcntl.LOCK_EX)
        code, _, err = run(capsys, "sweep", str(f), "--no-progress")
    assert code == 1 and "another sweep is writing to" in err
    code, _, err = run(capsys, "trial", "--seed", "0", "--set", "options.duration=0.01",
                       "--plot", str(tmp_path / "missing" / "t.png"))
    assert code == 1 and err.startswith("screwsim trial: error: ")


def test_paper_says_which_tasks_are_missing_and_runs_nothing(capsys, monkeypatch):
    from screwsim import trial

    tasks = {k: v for k, v in trial.TASKS.items() if k not in ("mount", "drive")}
    monkeypatch.setattr(trial, "TASKS", tasks)
    code, out, err = run(capsys, "paper", "--trials", "2")
    assert code == 1 and out == ""
    assert "the task(s) 'mount', 'drive' are not registered in screwsim.trial.TASKS" in err
    assert "nothing was run" in err


def test_paper_report_puts_ours_beside_the_paper_and_never_invents_numbers():
    import pandas as pd

    mount = pd.DataFrame({"success": [True, False], "failure": [None, "joint_limit"],
                          "drive_found": [True, True], "inserted": [True, False],
                          "mount_time_s": [6.0, 9.0], "sim_time_s": [6.0, 9.0],
                          "wall_time_s": [0.1, 0.2]})
    drive = pd.DataFrame({"success": [True, True], "failure": [None, None],
                          "sim_time_s": [10.0, 11.0], "wall_time_s": [0.3, 0.4]})
    text = paper_report(mount, drive, wall=1.0, workers=2)
    assert "2/2" in text and "1/2" in text and "median 7.5 s (6-9)" in text
    assert "n/a (no drive: mean_iteration_time_s)" in text  # not measured -> said so
    assert "n/a (no mount: normal_force_min_n, normal_force_max_n)" in text
    assert "36.0x real time" in text and "mount: joint_limit 1" in text
    assert "15/20 (5 joint-limit failures)" in text


def test_bench_prints_one_table_beside_bare_mj_step(capsys):
    code, out, _ = run(capsys, "bench", "--quick")
    assert code == 0
    assert "whole trial: 'fasten'" in out and "simulated" in out
    for row in ("thread wrench", "control tick", "runner overhead per tick"):
        assert row in out
    assert out.count(" us ") >= 8


def test_view_without_a_display_says_so_and_exits_1(capsys, monkeypatch):
    monkeypatch.delenv("DISPLAY", raising=False)
    monkeypatch.delenv("WAYLAND_DISPLAY", raising=False)
    code, _, err = run(capsys, "view", "--seed", "0")
    assert code == 1 and "no display" in err and "xvfb-run" in err


def test_parser_lists_every_command():
    sub = next(a for a in build_parser()._actions if a.dest == "command")
    assert sorted(sub.choices) == sorted(COMMANDS)


def test_trial_with_sensor_faults_says_so(capsys):
    code, out, _ = run(capsys, "trial", "--task", "hold", "--seed", "0", "--set",
                       "options.duration=0.1", "--set", "sensor.force_noise=0.05", "--set",
                       "sensor.latency=0.002")
    assert code == 0 and "sensor      force_noise 0.05, latency 0.002" in out
    code, out, _ = run(capsys, "trial", "--task", "hold", "--seed", "0", "--set",
                       "options.duration=0.1")
    assert code == 0 and "sensor " not in out
