"""The process's environment failing under the command line (real subprocesses, with timeouts):
a broken pipe ends quietly, stdout on a full disk, a closed stderr, too few file descriptors and
an unwritable log each give at most one line, never a traceback."""

from __future__ import annotations

import json
import os
import resource
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
ENV = {**os.environ, "PYTHONPATH": str(ROOT)}
#: A command whose run function raises: the last-resort path (an internal error, logged).
BOOM = (
    "import sys, paraservo_viz.cli as c, paraservo_viz.cli.simulate as s\n"
    "def boom(args): raise RuntimeError('boom')\n"
    "s.cmd_simulate.__code__ = boom.__code__\n"
    "sys.exit(c.main(['simulate']))\n"
)


def run(args, **kw):
    kw.setdefault("stdout", subprocess.PIPE)
    kw.setdefault("stderr", subprocess.PIPE)
    return subprocess.run(args, cwd=ROOT, env=kw.pop("env", ENV), timeout=120, **kw)


def cli(*args, **kw):
    return run([sys.executable, "-m", "paraservo_viz", *args], **kw)


def lines(stderr: bytes) -> list[str]:
    """stderr's lines other than the scenario's notes."""
    return [ln for ln in stderr.decode().splitlines() if not ln.startswith("note: ")]


def test_a_broken_pipe_ends_quietly():
    read, write = os.pipe()
    os.close(read)  # the reader is gone before the first byte (``| head -c 0``)
    try:
        r = cli("simulate", "--steps", "3", "--json", stdout=write)
    finally:
        os.close(write)
    assert r.returncode == 141, r.stderr  # 128 + SIGPIPE, as a shell reports a killed writer
    assert lines(r.stderr) == [], r.stderr
    # through a shell pipeline: 0 or 141 whichever end wins the race, never a word on stderr
    r = run(["sh", "-c", f"'{sys.executable}' -m paraservo_viz compare --steps 3 --json | head -c 20"])
    assert r.returncode == 0 and len(r.stdout) == 20 and lines(r.stderr) == [], r.stderr


def test_stdout_on_a_full_disk_is_one_line():
    with open("/dev/full", "wb") as full:
        r = cli("simulate", "--steps", "3", "--json", stdout=full)
    assert r.returncode == 2
    assert lines(r.stderr) == ["error: standard output: cannot write (No space left on device)"]


def test_a_closed_stderr_never_crashes(tmp_path):
    out = tmp_path / "run.json"
    ok = run(["sh", "-c", f"exec '{sys.executable}' -m paraservo_viz simulate --steps 3 --json --out {out} 2>&-"])
    assert ok.returncode == 0 and json.loads(ok.stdout)["steps"] == 3
    assert json.loads(out.read_text())["format"] == "paraservo-viz trajectory"  # nothing else written into it
    bad = run(["sh", "-c", f"exec '{sys.executable}' -m paraservo_viz simulate --scenario missing.json 2>&-"])
    assert bad.returncode == 2 and bad.stdout == b""


def test_too_few_file_descriptors_is_one_line(tmp_path):
    def limit():  # 8: the process here inherits no descriptor but 0-2 (a shell's ``ulimit -n 12`` often has more)
        resource.setrlimit(resource.RLIMIT_NOFILE, (8, 8))

    r = cli("plot", "paper", "--steps", "3", "--out", str(tmp_path / "run.pdf"), preexec_fn=limit)
    assert r.returncode == 2, r.stderr
    assert lines(r.stderr) == ["error: Too many open files: raise the limit of open files (ulimit -n), now 8"]
    assert list(tmp_path.iterdir()) == []


def test_an_unwritable_log_is_named_with_the_reason(tmp_path):
    full = run([sys.executable, "-c", BOOM], env={**ENV, "PARASERVO_LOG": "/dev/full"})
    assert full.returncode == 1
    assert lines(full.stderr) == [
        "internal error: RuntimeError: boom (no details kept: PARASERVO_LOG=/dev/full cannot be written: "
        "No space left on device)"
    ]
    missing = str(tmp_path / "no" / "x.log")
    r = run([sys.executable, "-c", BOOM], env={**ENV, "PARASERVO_LOG": missing, "TMPDIR": str(tmp_path)})
    assert r.returncode == 1
    fallback = tmp_path / "paraservo-viz.log"
    assert lines(r.stderr) == [
        f"internal error: RuntimeError: boom (details in {fallback}; PARASERVO_LOG={missing} cannot be opened: "
        "No such file or directory)"
    ]
    assert "RuntimeError: boom" in fallback.read_text()  # the details are where the line says
