"""The `tomp` console script of the installed package (`tomp._tomp.main`, the tomp-cli library)
against the `tomp` binary of the same checkout."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import tomp

SCRIPT = Path(sys.executable).parent / "tomp"


def run(*args: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        [str(SCRIPT), *args], capture_output=True, text=True, timeout=120
    )


def test_the_script_is_installed_next_to_the_interpreter():
    assert SCRIPT.is_file(), f"{SCRIPT} missing: is the wheel installed in this environment?"


def test_version():
    r = run("--version")
    assert r.returncode == 0, r.stderr
    assert r.stdout.strip() == f"tomp {tomp.__version__}" == "tomp 0.2.0"


def test_help_lists_the_commands_of_the_binary(cli):
    r = run("--help")
    assert r.returncode == 0, r.stderr
    binary = subprocess.run(
        [str(cli), "--help"], capture_output=True, text=True, check=True
    )
    assert r.stdout == binary.stdout
    assert "model" in r.stdout and "plan" in r.stdout


def test_exit_codes_of_argument_errors_and_failed_commands(tmp_path):
    r = run("no-such-command")
    assert r.returncode == 2
    assert "unrecognized subcommand" in r.stderr
    missing = tmp_path / "missing.tomp"
    r = run("model", "info", str(missing))
    assert r.returncode == 1
    assert r.stderr.startswith("error: ") and str(missing) in r.stderr


def test_model_info_json_equals_the_binary(cli, model_path: Path):
    r = run("model", "info", str(model_path), "--json")
    assert r.returncode == 0, r.stderr
    info = json.loads(r.stdout)
    binary = subprocess.run(
        [str(cli), "model", "info", str(model_path), "--json"],
        capture_output=True,
        text=True,
        check=True,
    )
    assert r.stdout == binary.stdout
    assert len(info["joint_names"]) == 6
    assert len(info["inputs"]) == 13
    assert info["scenario"]


def test_main_raises_system_exit(monkeypatch, capfd):
    monkeypatch.setattr(sys, "argv", ["tomp", "--version"])
    try:
        tomp._tomp.main()
    except SystemExit as e:
        assert e.code == 0
    else:
        raise AssertionError("main() returned")
    assert capfd.readouterr().out.strip() == "tomp 0.2.0"


def test_ctrl_c_ends_a_running_command(tmp_path):
    """Python's SIGINT handler would only note the signal while Rust runs without the GIL;
    `main` restores the default action, so Ctrl-C ends the command as it ends the binary."""
    import signal

    p = subprocess.Popen(
        [str(SCRIPT), "demo", "--quiet", "--out", str(tmp_path / "demo")],
        stdout=subprocess.PIPE,
        stderr=subprocess.DEVNULL,
        text=True,
    )
    try:
        first = p.stdout.readline()  # printed by the Rust code: main() is running
        assert first.startswith("tomp demo:"), first
        p.send_signal(signal.SIGINT)
        # Immediately: the demo would run for seconds more (and then exit by the signal anyway).
        assert p.wait(timeout=5) == -signal.SIGINT
    finally:
        if p.poll() is None:
            p.kill()
            p.wait()
        p.stdout.close()
