"""The README's and docs/*.md's examples run as printed.

Every fenced block of README.md and docs/*.md is one of:

- a ``python`` block: run from an empty folder (``>>>`` blocks as doctests, the others with
  ``exec``); it fails on any exception or, for a doctest, any printed difference;
- a command block (any block with lines starting ``$ ``): its commands run one after the
  other in an empty folder, and what each prints (stdout and stderr together, in order)
  must equal the lines printed under it, after the masks below;
- anything else (a synopsis, a benchmark's printout, ``make``): not an example, not run.

The folder holds a copy of the checkout's ``examples/``. Commands: ``seacam ARGS`` runs
in-process through ``seacam.cli.main`` (a trailing ``\\`` continues a line; ``$VAR``, ``$?``
and ``*`` are expanded as a shell would; ``A; B`` runs both); also ``cat F``, ``head -N F``,
``echo TEXT`` (``> F`` writes it), ``NAME=VALUE`` and ``python -c CODE`` (in-process).
Nothing else.

Masks (applied to both the printed and the actual lines):

1. progress-bar lines (drawn with ``━``, on a terminal only) and blank lines are dropped;
2. timings vary: a number followed by `` ms`` or `` s``, a JSON value whose key is
   ``seconds`` or ends in ``_seconds``, and a CSV field under such a header become ``<t>``;
3. the real-data folder's absolute path is printed as ``$SEACAM_DATA``, the folder the
   example runs in as ``.``;
4. a number printed with more than 9 significant digits (Python's shortest repr of a float)
   is compared to 9: its last digits are floating-point rounding, which a faster kernel or
   another CPU changes (1387.6295800966936 and 1387.6295800966939 are the same figure), while
   any change a reader would see stays a difference.

An HTML comment right before a block steers it: ``<!-- docs-test: skip REASON -->`` (the
reason shows in the test report); ``<!-- docs-test: slow REASON -->`` (run only with
``SEACAM_DOCS_SLOW=1``, skipped with the reason otherwise); or ``<!-- docs-test: setup``
... ``-->`` with ``$ `` lines that make the block's inputs (run the same way, output not
compared, exit code 0 required). ``>>>`` blocks of one page share their names, in order. A block that
names ``$SEACAM_DATA`` or ``data_dir()`` needs the real data (skipped without it, see conftest.py).
"""

from __future__ import annotations

import contextlib
import doctest
import difflib
import glob
import io
import os
import re
import shlex
import shutil
from dataclasses import dataclass, field
from pathlib import Path

import pytest

from conftest import require_real_data
from seacam.cli import main
from seacam.io.data import data_dir

ROOT = Path(__file__).resolve().parents[1]
PAGES = [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md"))]
FENCE = re.compile(r"^```(\S*)\s*$")
STEER = re.compile(r"<!--\s*docs-test:\s*(skip|slow|setup)(.*?)-->", re.S)
SLOW_ENV = "SEACAM_DOCS_SLOW"


@dataclass
class Block:
    page: Path
    line: int            # the opening fence's line number (1-based)
    lang: str
    text: str
    skip: str | None = None
    slow: str | None = None
    setup: list[str] = field(default_factory=list)

    @property
    def where(self) -> str:
        return f"{self.page.relative_to(ROOT)}:{self.line}"

    @property
    def is_commands(self) -> bool:
        return self.lang != "python" and any(line.startswith("$ ") for line in self.text.splitlines())


def blocks_of(page: Path) -> list[Block]:
    """The fenced blocks of a page, each with the docs-test comment right before it."""
    lines = page.read_text().splitlines()
    blocks, i = [], 0
    while i < len(lines):
        opening = FENCE.match(lines[i])
        if not opening:
            i += 1
            continue
        end = next(j for j in range(i + 1, len(lines)) if lines[j].startswith("```"))
        block = Block(page, i + 1, opening.group(1), "\n".join(lines[i + 1:end]) + "\n")
        before = "\n".join(lines[max(0, i - 40):i]).rstrip()
        steer = list(STEER.finditer(before))
        if steer and before.endswith("-->") and steer[-1].end() == len(before):
            kind, body = steer[-1].group(1), steer[-1].group(2)
            if kind in ("skip", "slow"):
                setattr(block, kind, body.strip())
            else:
                block.setup = command_lines(body)
        blocks.append(block)
        i = end + 1
    return blocks


def command_lines(text: str) -> list[str]:
    """The ``$ `` commands of a text, continuation lines joined."""
    commands, current = [], None
    for line in text.splitlines():
        if current is not None:
            current += " " + line.strip()
        elif line.startswith("$ "):
            current = line[2:].strip()
        if current is not None and current.endswith("\\"):
            current = current[:-1].rstrip()
            continue
        if current is not None:
            commands.append(current)
            current = None
    return commands


def commands_and_output(text: str) -> list[tuple[str, list[str]]]:
    """(command, printed lines) pairs of a command block."""
    pairs, lines, i = [], text.splitlines(), 0
    while i < len(lines):
        if not lines[i].startswith("$ "):
            i += 1
            continue
        command = lines[i][2:].strip()
        while command.endswith("\\"):
            i += 1
            command = command[:-1].rstrip() + " " + lines[i].strip()
        i += 1
        printed = []
        while i < len(lines) and not lines[i].startswith("$ "):
            printed.append(lines[i])
            i += 1
        while printed and not printed[-1].strip():
            printed.pop()  # a blank line separates commands
        pairs.append((command, printed))
    return pairs


class Shell:
    """The few commands the docs use, in one folder; ``run`` returns what one prints."""

    def __init__(self, monkeypatch):
        self.monkeypatch, self.rc = monkeypatch, 0

    def run(self, line: str) -> str:
        return "".join(self.run_one(command) for command in split_commands(line))

    def run_one(self, command: str) -> str:
        redirect = None
        if re.fullmatch(r"echo .+ > \S+", command):
            command, redirect = command.rsplit(" > ", 1)
        words = expand_globs(shlex.split(os.path.expandvars(command.replace("$?", str(self.rc)))))
        out = io.StringIO()
        if words[0] == "seacam":
            with contextlib.redirect_stdout(out), contextlib.redirect_stderr(out):
                try:
                    self.rc = main(words[1:])
                except SystemExit as done:  # a command may still exit
                    self.rc = done.code if isinstance(done.code, int) else 1
            return out.getvalue()
        self.rc = 0
        if re.fullmatch(r"[A-Za-z_]\w*=\S+", command):
            name, value = command.split("=", 1)
            self.monkeypatch.setenv(name, os.path.expandvars(value))
        elif words[:2] == ["python", "-c"]:
            with contextlib.redirect_stdout(out), contextlib.redirect_stderr(out):
                exec(compile(words[2], command, "exec"), {"__name__": "__main__"})
            return out.getvalue()
        elif words[0] == "echo":
            text = " ".join(words[1:]) + "\n"
            if redirect is None:
                return text
            Path(redirect).write_text(text)
        elif words[0] in ("cat", "head"):
            count = int(words[1][1:]) if words[0] == "head" and re.fullmatch(r"-\d+", words[1]) else None
            path = Path(words[-1])
            if not path.is_file():
                self.rc = 1
                return f"{words[0]}: {words[-1]}: No such file or directory\n"
            return "".join(path.read_text().splitlines(True)[:count])
        else:
            raise AssertionError(f"the docs test cannot run {command!r} (see its docstring)")
        return ""


def split_commands(line: str) -> list[str]:
    """``A; B`` as [A, B], a ``;`` inside quotes left alone."""
    commands, start, quote = [], 0, None
    for k, char in enumerate(line):
        if quote:
            quote = None if char == quote else quote
        elif char in "'\"":
            quote = char
        elif line.startswith("; ", k):
            commands.append(line[start:k])
            start = k + 2
    return [*commands, line[start:]]


def expand_globs(words: list[str]) -> list[str]:
    """``*`` patterns replaced by the sorted names they match, as a shell does."""
    return [w for word in words for w in (sorted(glob.glob(word)) or [word] if "*" in word else [word])]


TIME = re.compile(r"\b\d+(\.\d+)?(?= m?s\b)")
TIME_KEY = re.compile(r'("(\w+_)?seconds":\s*)[-\d.e+]+')
LONG_NUMBER = re.compile(r"(?<![\w.])-?\d+\.\d+(e[-+]?\d+)?(?![\w.])")


def nine_digits(match: re.Match) -> str:
    """Mask 4: a float with more than 9 significant digits, rounded to 9."""
    text = match.group(0)
    digits = len(text.lstrip("-").split("e")[0].replace(".", "").lstrip("0"))
    return f"{float(text):.9g}" if digits > 9 else text


def masked(lines: list[str], folder: Path) -> list[str]:
    """The masks of the module docstring, in order."""
    replace = [(str(data_dir().resolve()), "$SEACAM_DATA"), (str(data_dir()), "$SEACAM_DATA"),
               (str(folder.resolve()), "."), (str(folder), ".")]
    result, time_columns = [], None
    for line in lines:
        if "━" in line or not line.strip():
            continue
        for old, new in replace:
            line = line.replace(old, new)
        fields = line.split(",")
        if len(fields) > 1 and any(f == "seconds" or f.endswith("_seconds") for f in fields):
            time_columns = (len(fields), [k for k, f in enumerate(fields)
                                          if f == "seconds" or f.endswith("_seconds")])
        elif time_columns and len(fields) == time_columns[0]:
            line = ",".join("<t>" if k in time_columns[1] else f for k, f in enumerate(fields))
        else:
            time_columns = None if "," not in line else time_columns
        line = TIME_KEY.sub(r"\1<t>", TIME.sub("<t>", line))
        result.append(LONG_NUMBER.sub(nine_digits, line).rstrip())
    return result


def all_blocks() -> list[Block]:
    return [block for page in PAGES for block in blocks_of(page)
            if block.lang == "python" or block.is_commands]


BLOCKS = all_blocks()


@pytest.mark.parametrize("block", BLOCKS, ids=[block.where for block in BLOCKS])
def test_docs_example_runs_as_printed(block: Block, tmp_path, monkeypatch):
    if block.skip is not None:
        pytest.skip(f"{block.where}: {block.skip}")
    if block.slow is not None and os.environ.get(SLOW_ENV, "") in ("", "0"):
        pytest.skip(f"{block.where}: slow, {block.slow} ({SLOW_ENV}=1 runs it)")
    if any(name in block.text + "".join(block.setup) for name in ("$SEACAM_DATA", "data_dir()")):
        require_real_data()
    monkeypatch.setenv("SEACAM_DATA", str(data_dir()))
    monkeypatch.setenv("COLUMNS", "200")  # rich and click wrap at the terminal's width
    shutil.copytree(ROOT / "examples", tmp_path / "examples")
    monkeypatch.chdir(tmp_path)
    shell = Shell(monkeypatch)
    for command in block.setup:
        printed = shell.run(command)
        assert shell.rc == 0, f"{block.where}: setup `{command}` exited {shell.rc}:\n{printed}"
    if block.lang == "python":
        run_python(block)
        return
    failures = []
    for command, printed in commands_and_output(block.text):
        actual = shell.run(command).splitlines()
        want, got = masked(printed, tmp_path), masked(actual, tmp_path)
        if want != got:
            diff = "\n".join(difflib.unified_diff(want, got, "printed", "actual", lineterm=""))
            failures.append(f"$ {command}\n{diff}")
    assert not failures, f"{block.where}: the printed output differs:\n" + "\n\n".join(failures)


def run_python(block: Block) -> None:
    if ">>>" in block.text:
        names: dict = {}
        earlier = [b for b in blocks_of(block.page) if b.lang == "python" and ">>>" in b.text
                   and b.line < block.line]
        for one in [*earlier, block]:  # the page's earlier doctests define what this one uses
            test = doctest.DocTestParser().get_doctest(one.text, names, one.where, str(one.page), one.line)
            report = io.StringIO()
            runner = doctest.DocTestRunner(optionflags=doctest.NORMALIZE_WHITESPACE | doctest.ELLIPSIS)
            runner.run(test, out=report.write, clear_globs=False)
            names = test.globs
            assert runner.failures == 0, f"{one.where}: doctest failed:\n{report.getvalue()}"
        return
    code = compile(block.text, block.where, "exec")
    try:
        exec(code, {"__name__": "__docs__"})
    except Exception as error:  # report the block and line, not this file's
        raise AssertionError(f"{block.where}: the python block raised "
                             f"{type(error).__name__}: {error}") from error


def test_the_pages_have_examples():
    """The parser finds the blocks (a broken fence pattern would make every page pass)."""
    assert len([b for b in BLOCKS if b.lang == "python"]) >= 5
    assert len([b for b in BLOCKS if b.is_commands]) >= 10
    assert commands_and_output("$ a \\\n  b\nout\n\n$ c\n") == [("a b", ["out"]), ("c", [])]
    assert split_commands("""echo 'a; b' > x; seacam -h""") == ["echo 'a; b' > x", "seacam -h"]


def test_the_masks_hide_only_what_varies(tmp_path):
    lines = ["took 25.0 ms and 2.6 s", '  "seconds": 0.11, "render_seconds": 3e-05', "ms 3 m",
             "file,seconds,x", "a,0.5,0.5", f"{tmp_path}/x.png", "estimate ━━━━ 3/3"]
    assert masked(lines, tmp_path) == ["took <t> ms and <t> s", '  "seconds": <t>, "render_seconds": <t>',
                                       "ms 3 m", "file,seconds,x", "a,<t>,0.5", "./x.png"]
    # mask 4: shortest-repr floats agree to 9 digits; a visible change stays a difference
    assert masked(['"row": 1387.6295800966936, -0.7955306626779708', "v1.2.3 x2.5"], tmp_path) == \
        masked(['"row": 1387.6295800966939, -0.7955306626779711', "v1.2.3 x2.5"], tmp_path) == \
        ['"row": 1387.62958, -0.795530663', "v1.2.3 x2.5"]
    assert masked(["1387.6295800966936"], tmp_path) != masked(["1387.6296800966936"], tmp_path)
