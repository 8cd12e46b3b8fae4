"""Stand-in for `.venv/bin/snakemake`, `.venv/bin/granflow` and `.venv/bin/python` while
tests/test_doc_commands.py runs the manual's code blocks: each command is checked cheaply
and logged as one JSON line to $DOC_COMMANDS_LOG.

- snakemake, python -m snakemake: a dry run (`-n`) of the command as written;
- python -m pytest: `--version`;
- granflow, python SCRIPT, python -m MODULE: logged with the names of the paths it gives
  that exist here; the test parses and runs them in its own process (no interpreter start
  per command).

It imports nothing heavy: a command costs a process start, a dry run a Snakemake run.
"""

from __future__ import annotations

import hashlib
import importlib
import json
import os
import re
import socket
import subprocess
import sys
import time
from pathlib import Path

PYTHON = os.environ.get("DOC_COMMANDS_PYTHON", sys.executable)


START = time.monotonic()


def log(**entry) -> None:
    entry["seconds"] = round(time.monotonic() - START, 2)
    with open(os.environ["DOC_COMMANDS_LOG"], "a") as fh:
        fh.write(json.dumps(entry) + "\n")


def run(cmd: list[str]) -> subprocess.CompletedProcess:
    return subprocess.run(cmd, capture_output=True, text=True, timeout=300)


def state_key(tool: str, args: list[str]) -> Path | None:
    """The cache file of a command: its tool, arguments and what it can read that a page
    changes (the names and sizes under results/, the YAML files beside it); None without
    $DOC_COMMANDS_CACHE."""
    cache = os.environ.get("DOC_COMMANDS_CACHE")
    if not cache:
        return None
    tree = sorted((str(p), p.stat().st_size) for p in Path("results").rglob("*")
                  if p.is_file()) if Path("results").is_dir() else []
    yamls = sorted((p.name, hashlib.sha256(p.read_bytes()).hexdigest())
                   for p in Path(".").glob("*.yaml"))
    digest = hashlib.sha256(json.dumps([tool, args, tree, yamls]).encode()).hexdigest()
    return Path(cache) / f"{digest}.json"


def cached(tool: str, args: list[str]) -> int | None:
    """The logged outcome of the same command in the same state, if a page ran it."""
    key = state_key(tool, args)
    if key is None or not key.exists():
        return None
    entry = json.loads(key.read_text())
    log(**{**entry, "mode": entry["mode"] + ", the same as another page's"})
    return 0 if entry["ok"] else 1


def finish(tool: str, args: list[str], mode: str, out: subprocess.CompletedProcess | None,
           ok: bool | None = None, why: str = "") -> int:
    rc = out.returncode if out is not None else 0
    ok = (rc == 0) if ok is None else ok
    text = "" if out is None else (out.stdout + out.stderr)[-3000:]
    entry = dict(tool=tool, args=args, mode=mode, ok=ok, why=why, output="" if ok else text)
    key = state_key(tool, args)
    if key is not None:  # whole or not at all: another page may read it at once
        part = key.with_suffix(f".{os.getpid()}.part")
        part.write_text(json.dumps(entry))
        os.replace(part, key)
    log(**entry)
    return 0 if ok else 1


def paths_exist(args: list[str]) -> bool:
    """Every argument that names a file or directory of the project (has a slash or a data
    suffix, and is no option or config override) exists."""
    for a in args:
        a = a.split("=", 1)[1] if a.startswith("--") and "=" in a else a
        if a.startswith("-") or "=" in a or "{" in a:
            continue
        if ("/" in a or re.search(r"\.(nc|yaml|jsonl|csv|json)$", a)) and not Path(a).exists():
            return False
    return True


def snakemake(args: list[str]) -> int:
    if "profiles/slurm" in args:
        try:
            importlib.import_module("snakemake_executor_plugin_slurm")
        except ImportError:
            return finish("snakemake", args, "skipped", None,
                          why="needs snakemake-executor-plugin-slurm (GRANFLOW_EXTRAS=slurm)")
    dry = ["-n", "--quiet=all", *args]
    server = os.environ.get("DOC_COMMANDS_SERVER")
    if not server:
        return finish("snakemake", args, "dry run", run([PYTHON, "-m", "snakemake", *dry]))
    with socket.socket(socket.AF_UNIX, socket.SOCK_STREAM) as conn:
        conn.connect(server)
        conn.sendall((json.dumps({"cwd": os.getcwd(), "args": dry}) + "\n").encode())
        data = b""
        while not data.endswith(b"\n"):
            chunk = conn.recv(65536)
            if not chunk:
                break
            data += chunk
    answer = json.loads(data)
    out = subprocess.CompletedProcess(dry, answer["rc"], answer["output"], "")
    return finish("snakemake", args, "dry run", out)


def deferred(tool: str, args: list[str]) -> int:
    """Log the command for the test to check, with where it ran and whether its paths exist."""
    log(tool=tool, args=args, mode="deferred", ok=True, why="", output="",
        cwd=os.getcwd(), paths_exist=paths_exist(args[1:] if tool == "python" else args))
    return 0


def granflow(args: list[str]) -> int:
    return deferred("granflow", args)


def python(args: list[str]) -> int:
    if args[:2] == ["-m", "snakemake"]:
        return snakemake(args[2:])
    if args[:2] == ["-m", "pytest"]:
        out = run([PYTHON, "-m", "pytest", "--version"])
        return finish("python", args, "pytest --version", out)
    return deferred("python", args)


if __name__ == "__main__":
    tool, argv = sys.argv[1], sys.argv[2:]
    again = cached(tool, argv) if tool != "granflow" else None
    if again is not None:
        sys.exit(again)
    sys.exit({"snakemake": snakemake, "granflow": granflow, "python": python}[tool](argv))
