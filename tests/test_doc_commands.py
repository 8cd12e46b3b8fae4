"""Every command of the manual runs as written, cheaply: the code blocks of README.md,
docs/, config/README.md and reference/README.md run in order, page by page, in a copy of the
project whose `.venv/bin/` holds stand-ins (tests/doc_commands_shim.py): Snakemake commands
as dry runs, granflow commands parsed by granflow's own parser (and run where they only read
a config or stored data, :data:`READERS`), scripts and modules found, every option the
command gives one of theirs (and run where they only read stored data); shell lines (mkdir,
cp, gunzip, loops) run for real; `bash setup.sh` is checked with `bash -n`; the inline
`` `.venv/bin/...` `` commands of the prose too. Placeholders of the pages (SCENE, ROOT,
<digest> ...) stand for one value each (:data:`PLACEHOLDERS`). What writes into the project
(`--page`, `vibration store`, `--collect reference/...`) is parsed, never run."""

from __future__ import annotations

import contextlib
import importlib.util
import io
import json
import os
import re
import runpy
import shutil
import subprocess
import sys
import tempfile
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
SHIM = Path(__file__).resolve().parent / "doc_commands_shim.py"
SERVER = Path(__file__).resolve().parent / "doc_commands_server.py"
PAGES = [ROOT / "README.md", *sorted((ROOT / "docs").rglob("*.md")),
         ROOT / "config" / "README.md", ROOT / "reference" / "README.md"]
#: what a block of commands starts with (other code blocks are output, YAML or Python)
COMMAND = re.compile(r"^(\.venv/bin/|nice |bash |GRANFLOW_EXTRAS=|mkdir |cp |gunzip |for |"
                     r"[a-z]+=\S+$)")
#: a page's placeholder -> the value the test puts in its place (whole words only)
PLACEHOLDERS = {
    "<default run>": "results-old", "<digest>": "abdff560", "<partition>": "part",
    "<account>": "acct", "<scene>": "theta~24/N~12500/gamma~0/dl~0.333/seed~1",
    "SCENE": "theta~24/N~12500/gamma~0/dl~0.333/seed~1", "FILE": "config/config.yaml",
    "ROOT_T": "results/protocol-t", "ROOT_G": "results/protocol-g", "ROOT": "results/protocol",
    "CLONE": "clone",
}
#: the project files the commands read, linked into the copy (config/ is copied)
LINKED = ("Snakefile", "workflow", "src", "benchmarks", "profiles", "reference", "setup.sh",
          "pyproject.toml", "tests")


#: commands that only read (stored data, a config): run for real where their paths exist
READERS = {"estimate", "manual", "hstop-tables", "tables", "vibration page"}
READER_SCRIPTS = {"benchmarks/hstop_row_fit.py", "benchmarks/phase_table.py"}


def code_blocks(text: str) -> list[tuple[str, str]]:
    """(language, body) of every fenced block and ('', body) of every indented block."""
    blocks = [(m.group(1), m.group(2)) for m in
              re.finditer(r"^ *```(\w*)\n(.*?)^ *```", text, re.S | re.M)]
    plain = re.sub(r"^ *```.*?^ *```", "", text, flags=re.S | re.M)
    for m in re.finditer(r"(?:^\n)((?:^ {4,}\S.*\n)+)", plain, re.M):
        body = m.group(1)
        indent = min(len(ln) - len(ln.lstrip()) for ln in body.splitlines() if ln.strip())
        blocks.append(("", "\n".join(ln[indent:] for ln in body.splitlines()) + "\n"))
    return blocks


def command_blocks(text: str) -> list[str]:
    """The page's blocks of commands, in order, then each command it writes inline
    (`` `.venv/bin/...` ``) as a block of its own."""
    blocks = [body for lang, body in code_blocks(text)
              if lang in ("", "sh", "bash", "console")
              and COMMAND.match(body.lstrip().splitlines()[0] if body.strip() else "")]
    prose = re.sub(r"^ *```.*?^ *```", "", text, flags=re.S | re.M)
    inline = re.findall(r"`(\.venv/bin/[^`\n]+)`", re.sub(r"\n(?=[^\n])", " ", prose))
    return blocks + [f"{cmd}\n" for cmd in dict.fromkeys(inline)]


def files_of(text: str) -> dict[str, str]:
    """YAML blocks whose first line names a file (`# my_sweep.yaml`): the files the
    commands read."""
    return {m.group(1): body for lang, body in code_blocks(text) if lang == "yaml"
            for m in [re.match(r"# (\S+\.ya?ml)\n", body)] if m}


def substitute(block: str) -> str:
    block = re.sub(r"(^|\s)(GRANFLOW_EXTRAS=\S+ )?bash setup\.sh", r"\1bash -n setup.sh",
                   block, flags=re.M)
    for name, value in PLACEHOLDERS.items():
        pattern = re.escape(name) if name.startswith("<") else rf"(?<![\w~/.-]){name}(?![\w])"
        block = re.sub(pattern, value, block)
    return block


def workspace(tmp: Path, files: dict[str, str]) -> Path:
    tmp.mkdir(parents=True, exist_ok=True)
    for name in LINKED:
        (tmp / name).symlink_to(ROOT / name)
    shutil.copytree(ROOT / "config", tmp / "config")
    bin_dir = tmp / ".venv" / "bin"
    bin_dir.mkdir(parents=True)
    for tool in ("snakemake", "granflow", "python"):
        (bin_dir / tool).write_text(f'#!/bin/sh\nexec "{sys.executable}" "{SHIM}" {tool} "$@"\n')
        (bin_dir / tool).chmod(0o755)
    for name, body in files.items():
        (tmp / name).write_text(body)
    return tmp


def run_page(page: Path, tmp: Path, files: dict[str, str], cache: Path,
             server: str | None = None) -> tuple[Path, list[dict], str]:
    ws = workspace(tmp, files)
    log = tmp / "commands.jsonl"
    env = {**os.environ, "DOC_COMMANDS_LOG": str(log), "DOC_COMMANDS_PYTHON": sys.executable,
           "DOC_COMMANDS_CACHE": str(cache), **({"DOC_COMMANDS_SERVER": server} if server else {}),
           "PYTHONPATH": os.pathsep.join([str(ROOT / "src"),
                                          os.environ.get("PYTHONPATH", "")]).rstrip(os.pathsep)}
    failures = []
    for block in command_blocks(page.read_text()):
        out = subprocess.run(["bash", "-e", "-c", substitute(block)], cwd=ws, env=env,
                             capture_output=True, text=True, timeout=300)
        if out.returncode != 0:
            failures.append(f"{block.strip()}\n-> exit {out.returncode}: "
                            f"{(out.stdout + out.stderr)[-1500:]}")
    entries = [json.loads(ln) for ln in log.read_text().splitlines()] if log.exists() else []
    return page, entries, "\n\n".join(failures)


@contextlib.contextmanager
def _in(cwd: str, argv: list[str] | None = None):
    old, old_argv = os.getcwd(), sys.argv
    out = io.StringIO()
    try:
        os.chdir(cwd)
        if argv is not None:
            sys.argv = argv
        with contextlib.redirect_stdout(out), contextlib.redirect_stderr(out):
            yield out
    finally:
        os.chdir(old)
        sys.argv = old_argv


def _options(source: str) -> set[str]:
    return set(re.findall(r"""["'](--?[A-Za-z][\w-]*)["']""", source))


def check_deferred(entry: dict) -> dict:
    """Parse (and, for a reader, run) a granflow command or a script in this process."""
    from granflow import cli
    args = entry["args"]
    if entry["tool"] == "granflow":
        try:
            with _in(entry["cwd"]):
                ns = cli.parser().parse_args(args)
        except SystemExit as err:
            return {**entry, "ok": err.code == 0, "mode": "parsed",
                    "why": "granflow's parser refused the arguments"}
        name = ns.command + (f" {ns.action}" if getattr(ns, "action", None) else "")
        writes = ns.command == "tables" and ns.page  # --page writes the page
        reads = (name in READERS or ns.command in READERS) and not writes
        if not (reads and entry["paths_exist"]):
            return {**entry, "mode": "parsed"}
        with _in(entry["cwd"]) as out:
            rc = cli.main(args)
        return {**entry, "mode": "run", "ok": rc == 0, "output": out.getvalue()[-2000:]}
    if args[0] == "-m":
        spec = importlib.util.find_spec(args[1])
        if spec is None or not spec.origin:
            return {**entry, "ok": False, "mode": "found", "why": f"no module {args[1]}"}
        script, rest = Path(spec.origin), args[2:]
    else:
        script, rest = Path(entry["cwd"]) / args[0], args[1:]
        if not script.is_file():
            return {**entry, "ok": False, "mode": "found", "why": f"no script {args[0]}"}
    used = {a.split("=", 1)[0] for a in rest if re.match(r"^--[a-z]", a)}
    missing = sorted(used - _options(script.read_text()))
    if missing:
        return {**entry, "ok": False, "mode": "options", "why": f"no options {missing}"}
    if args[0] in READER_SCRIPTS and entry["paths_exist"]:
        with _in(entry["cwd"], [str(script), *rest]) as out:
            try:
                runpy.run_path(str(script), run_name="__main__")
                code = 0
            except SystemExit as err:
                code = err.code or 0
        return {**entry, "mode": "run", "ok": code == 0, "output": out.getvalue()[-2000:]}
    return {**entry, "mode": "options checked"}


@contextlib.contextmanager
def snakemake_server():
    """tests/doc_commands_server.py started (Snakemake and the workflow's imports loaded once),
    yielding its socket (the shim's $DOC_COMMANDS_SERVER); stopped after."""
    folder = Path(tempfile.mkdtemp(prefix="gfdoc"))
    sock = folder / "s"
    env = {**os.environ, "PYTHONPATH": os.pathsep.join(
        [str(ROOT / "src"), os.environ.get("PYTHONPATH", "")]).rstrip(os.pathsep)}
    proc = subprocess.Popen([sys.executable, str(SERVER), str(sock)], stdout=subprocess.PIPE,
                            text=True, env=env)
    try:
        assert proc.stdout.readline().strip() == "ready", "the Snakemake server did not start"
        yield str(sock)
    finally:
        proc.terminate()
        proc.wait(timeout=30)
        shutil.rmtree(folder, ignore_errors=True)


@pytest.fixture(scope="module")
def server():
    with snakemake_server() as sock:
        yield sock


@pytest.fixture(scope="module")
def checked(tmp_path_factory, server) -> dict[Path, tuple[list[dict], str]]:
    files = {k: v for p in PAGES for k, v in files_of(p.read_text()).items()}
    pages = [p for p in PAGES if command_blocks(p.read_text())]
    tmps = [tmp_path_factory.mktemp(p.stem) for p in pages]
    cache = tmp_path_factory.mktemp("cache")
    with ThreadPoolExecutor(max_workers=max(2, os.cpu_count() or 2)) as pool:
        done = list(pool.map(lambda a: run_page(*a, files, cache, server), zip(pages, tmps)))
    return {page: ([check_deferred(e) if e["mode"] == "deferred" else e for e in entries],
                   failures) for page, entries, failures in done}


def test_the_manual_has_its_commands():
    found = {p.relative_to(ROOT).as_posix(): len(command_blocks(p.read_text())) for p in PAGES}
    for page in ("README.md", "docs/tutorial/first-run.md", "docs/how-to/studies.md",
                 "docs/how-to/cluster.md", "docs/explanation/ladder.md",
                 "reference/README.md"):
        assert found[page] > 0, page
    assert "my_sweep.yaml" in files_of((ROOT / "README.md").read_text())


@pytest.mark.parametrize("page", [p for p in PAGES if command_blocks(p.read_text())],
                         ids=lambda p: p.relative_to(ROOT).as_posix())
def test_every_command_of_the_page_runs_as_written(page, checked):
    entries, failures = checked[page]
    bad = [f"{e['tool']} {' '.join(e['args'])} [{e['mode']}] {e['why']}\n{e['output']}"
           for e in entries if not e["ok"]]
    assert not bad and not failures, "\n\n".join(bad + [failures])
    assert entries or not any(t in block for block in command_blocks(page.read_text())
                              for t in (".venv/bin/",)), "no command was checked"


def test_every_python_block_of_the_manual_compiles():
    import ast
    for page in PAGES:
        for lang, body in code_blocks(page.read_text()):
            if lang == "python":
                ast.parse(body, filename=str(page.relative_to(ROOT)))


def test_a_wrong_command_is_caught(tmp_path, server):
    """A subcommand granflow does not have, an option a script does not take, a preset that
    does not exist: each fails the check."""
    cwd = str(ROOT)
    bad = [{"tool": "granflow", "args": ["nosuch"], "cwd": cwd, "paths_exist": True},
           {"tool": "granflow", "args": ["estimate", "config/config.yaml", "--nosuch"],
            "cwd": cwd, "paths_exist": True},
           {"tool": "python", "args": ["benchmarks/hstop_row_fit.py", "x", "--nosuch", "1"],
            "cwd": cwd, "paths_exist": False},
           {"tool": "python", "args": ["benchmarks/nosuch.py"], "cwd": cwd,
            "paths_exist": False}]
    for entry in bad:
        assert not check_deferred({**entry, "mode": "deferred", "ok": True, "why": "",
                                   "output": ""})["ok"], entry
    good = check_deferred({"tool": "granflow", "args": ["manual", "config"], "cwd": cwd,
                           "paths_exist": True, "mode": "deferred", "ok": True, "why": "",
                           "output": ""})
    assert good["ok"] and good["mode"] == "run"
    page = tmp_path / "page.md"
    page.write_text("Text.\n\n    .venv/bin/snakemake --config fidelity=nosuch\n")
    for via in (server, None):  # the server's fork, and a Snakemake of its own
        (tmp_path / f"cache-{bool(via)}").mkdir()
        _, entries, failures = run_page(page, tmp_path / f"ws-{bool(via)}", {},
                                        tmp_path / f"cache-{bool(via)}", via)
        assert failures and entries and not entries[0]["ok"]
        assert "nosuch" in entries[0]["output"], entries[0]["output"]


def test_the_inline_commands_of_the_prose_name_what_exists():
    """The commands the prose names in passing (`` `snakemake --cores 2 phase` ``,
    `` `granflow tables NAME --page` ``, synopses included) name rules and targets the
    workflow has, subcommands granflow has, and options those subcommands take."""
    from granflow import cli
    sub = next(a for a in cli.parser()._actions if a.__class__.__name__ ==
               "_SubParsersAction")
    rules = set(re.findall(r"^rule (\w+):", "\n".join(
        p.read_text() for p in [ROOT / "Snakefile", *(ROOT / "workflow").rglob("*.smk")]),
        re.M))
    bad = []
    for page in PAGES:
        prose = re.sub(r"\n(?=[^\n])", " ", re.sub(r"^ *```.*?^ *```", "", page.read_text(),
                                                   flags=re.S | re.M))
        for tool, rest in re.findall(r"`(?:\.venv/bin/)?(snakemake|granflow) ([^`]+)`", prose):
            words = rest.split()
            if tool == "granflow":
                if words[0].startswith("-"):
                    continue
                if words[0] not in sub.choices:
                    bad.append(f"{page.name}: granflow {rest}")
                    continue
                opts = {o for a in sub.choices[words[0]]._actions for o in a.option_strings}
                bad += [f"{page.name}: granflow {rest}: {w}" for w in words[1:]
                        if w.startswith("--") and w.split("=")[0] not in opts]
            else:
                targets = [w for w in words if re.fullmatch(r"[a-z_]+", w)
                           and not re.match(r"^(fidelity|seeds|study)", w)]
                prev = dict(zip(words[1:], words[:-1]))
                targets = [t for t in targets if not str(prev.get(t, "")).startswith("-")]
                bad += [f"{page.name}: snakemake {rest}: no rule {t}" for t in targets
                        if t not in rules]
    assert not bad, bad
