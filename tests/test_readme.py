"""README.md cannot go stale: every ```python block runs (in a temporary folder beside the
repository's cases/), and every `turnout ...` line of its ```bash blocks is a command that
exists with options it takes (parsed, not run)."""

from __future__ import annotations

import re
import shlex
from pathlib import Path

import pytest
from typer.main import get_command

from turnout.cli import app

REPO = Path(__file__).resolve().parents[1]
README = REPO / "README.md"


def blocks(language: str) -> list[tuple[int, str]]:
    """(first line number, text) of every fenced block of ``language``."""
    text = README.read_text(encoding="utf-8")
    out = []
    for match in re.finditer(rf"^```{language}\n(.*?)^```", text, flags=re.M | re.S):
        out.append((text.count("\n", 0, match.start()) + 2, match.group(1)))
    return out


def is_slow(code: str) -> bool:
    """A block needs the 47 m turnout (its modes, minutes of CPU) or runs a whole study."""
    turnout_case = re.search(r"cases/(through|diverging)-", code) is not None
    whole_study = "Study.comparison(" in code and "quick=True" not in code
    return turnout_case or whole_study


PYTHON = [
    pytest.param(code, id=f"line{line}", marks=[pytest.mark.slow] if is_slow(code) else [])
    for line, code in blocks("python")
]
COMMANDS = [
    pytest.param(line.strip(), id=f"line{first + i}")
    for first, text in blocks("bash")
    for i, line in enumerate(text.splitlines())
    if line.strip().startswith("turnout ")
]


def test_the_readme_has_examples():
    assert len(PYTHON) >= 4 and len(COMMANDS) >= 20
    assert any(p.marks for p in PYTHON)  # the slow ones are marked
    assert sum(1 for p in PYTHON if not p.marks) >= 3  # and fast ones run in `make test`


@pytest.mark.parametrize("code", PYTHON)
def test_python_block_runs(code, tmp_path, monkeypatch):
    (tmp_path / "cases").symlink_to(REPO / "cases", target_is_directory=True)
    monkeypatch.chdir(tmp_path)
    import matplotlib.pyplot as plt

    try:
        exec(compile(code, str(README), "exec"), {"__name__": "__readme__"})
    finally:
        plt.close("all")


def parse(line: str) -> str:
    """Parse a command line like the shell and the CLI would, without running the command;
    returns the command's name. Unknown commands or options, bad values raise."""
    args = shlex.split(line, comments=True)[1:]
    command, context, name = get_command(app), None, "turnout"
    while hasattr(command, "get_command"):  # a group: the next word names its command
        context = command.make_context(name, list(args), parent=context, resilient_parsing=True)
        name, args = args[0], args[1:]
        command = command.get_command(context, name)
        assert command is not None, f"no command {name!r} in {line!r}"
    command.make_context(name, list(args), parent=context)
    return name


@pytest.mark.parametrize("line", COMMANDS)
def test_bash_line_is_a_command_with_its_options(line):
    parse(line)


def test_a_stale_line_would_fail():
    with pytest.raises(Exception, match="No such option"):
        parse("turnout receptance --cutoff 750")
    with pytest.raises(AssertionError, match="no command"):
        parse("turnout simulate cases/plain-line-160.toml")
