"""A Snakemake that has already started, for tests/test_doc_commands.py: it imports Snakemake
and the granflow modules the workflow imports once, then serves each dry run of the manual
in a fork of itself, several at once (a Unix socket at argv[1]; one JSON request
``{"cwd", "args"}`` per connection, one JSON answer ``{"rc", "output"}``). A dry run so costs
its DAG, not its imports. The test kills it when done."""

from __future__ import annotations

import json
import os
import signal
import socket
import sys
import tempfile

import importlib

#: imported once, before the forks: Snakemake and what workflow/rules/common.smk imports
#: (the heavy part of a dry run's start)
PRELOADED = ("snakemake.cli", "granflow.engine.launch", "granflow.model.config",
             "granflow.model.cost", "granflow.model.sweep", "granflow.present.figures.particles",
             "granflow.present.figures.registry", "granflow.present.progress",
             "granflow.present.report")
for _module in PRELOADED:
    importlib.import_module(_module)


def _read(conn: socket.socket) -> dict:
    data = b""
    while not data.endswith(b"\n"):
        chunk = conn.recv(65536)
        if not chunk:
            break
        data += chunk
    return json.loads(data or b"{}")


def serve(conn: socket.socket) -> None:
    """In a fork: become ``snakemake ARGS`` in ``cwd``, answer its exit status and its last
    output, and exit."""
    code, out = 1, tempfile.TemporaryFile("w+")
    try:
        request = _read(conn)
        os.chdir(request["cwd"])
        os.dup2(out.fileno(), 1)
        os.dup2(out.fileno(), 2)
        sys.argv = ["snakemake", *request["args"]]
        importlib.import_module("snakemake.cli").main(request["args"])
        code = 0
    except SystemExit as err:
        code = err.code if isinstance(err.code, int) else (0 if err.code is None else 1)
    except BaseException:  # noqa: BLE001 - reported through the exit status
        import traceback
        traceback.print_exc()
    finally:
        sys.stdout.flush()
        sys.stderr.flush()
        out.seek(0)
        conn.sendall((json.dumps({"rc": code, "output": out.read()[-3000:]}) + "\n").encode())
        conn.close()
        os._exit(0)


def main(path: str) -> None:
    signal.signal(signal.SIGCHLD, signal.SIG_IGN)  # the forks reap themselves
    server = socket.socket(socket.AF_UNIX, socket.SOCK_STREAM)
    server.bind(path)
    server.listen(16)
    print("ready", flush=True)
    while True:
        conn, _ = server.accept()
        if os.fork() == 0:
            server.close()
            serve(conn)
        conn.close()


if __name__ == "__main__":
    main(sys.argv[1])
