"""Progress bars only when stderr is a terminal: every command follows one rule
(:func:`fsjf.cli.progress.show_progress`), so ``fsjf global 2> log`` gets no bar."""

from __future__ import annotations

import argparse
import contextlib
import io

import pytest

from fsjf.cli import main
from fsjf.cli.progress import show_progress, stderr_is_terminal
from fsjf.scenarios.spec import scenario_dir


class _Terminal(io.StringIO):
    """A stderr that says it is a terminal (and records what is written to it)."""

    def isatty(self) -> bool:
        return True


def _short(tmp_path, name: str, duration_s: float) -> str:
    path = tmp_path / f"short-{name}.toml"
    text = scenario_dir().joinpath(f"{name}.toml").read_text()
    path.write_text(text.replace("duration_s = 40.0", f"duration_s = {duration_s}"))
    return str(path)


def _stderr_of(argv, stream) -> str:
    with contextlib.redirect_stderr(stream), contextlib.redirect_stdout(io.StringIO()):
        code = main(argv)
    assert code in (0, 1), (code, stream.getvalue())  # the verdict is not what is tested here
    return stream.getvalue()


def _has_bar(text: str) -> bool:
    """tqdm redraws with carriage returns and draws ``NN%|``."""
    return "\r" in text or "%|" in text


def test_the_rule():
    quiet, loud = argparse.Namespace(quiet=True), argparse.Namespace(quiet=False)
    with contextlib.redirect_stderr(_Terminal()):
        assert stderr_is_terminal() and show_progress(loud) and not show_progress(quiet)
        assert show_progress(argparse.Namespace())  # a command without --quiet
    with contextlib.redirect_stderr(io.StringIO()):
        assert not stderr_is_terminal() and not show_progress(loud)
    closed = io.StringIO()
    closed.close()
    with contextlib.redirect_stderr(closed):
        assert not stderr_is_terminal()


SAMPLING = ["--samples", "128", "--jobs", "1"]
COMMANDS = {
    "global": lambda tmp: ["global", *SAMPLING, "--json"],
    "sweep-mass": lambda tmp: ["sweep-mass", *SAMPLING, "--masses", "1e3,1e6", "--json"],
    "select-active": lambda tmp: ["select-active", "--samples", "64", "--jobs", "1", "--task-dim", "5"],
    # atlas and robust draw one bar step per cell or trial, whatever it runs: the cheapest
    # scenario there is (pd-regulate for 1 s, no plan to solve) and the fewest trials
    "atlas": lambda tmp: [
        "atlas",
        "--scenario",
        _short(tmp, "pd-regulate", 1.0),
        "--failures",
        "1",
        "--jobs",
        "1",
        "--out",
        str(tmp / "atlas"),
    ],  # fmt: skip
    "robust": lambda tmp: [
        "robust",
        _short(tmp, "pd-regulate", 1.0),
        "--trials",
        "1",
        "--jobs",
        "1",
        "--out",
        str(tmp / "robust"),
    ],
    # --no-figures: the bar is the simulation's; the figures are drawn after it, without one
    "run": lambda tmp: ["run", _short(tmp, "pd-regulate", 2.0), "--no-figures", "--out", str(tmp / "run")],
}


@pytest.mark.parametrize("command", sorted(COMMANDS))
def test_no_bar_when_stderr_is_not_a_terminal(tmp_path, command):
    """As ``fsjf COMMAND 2> file``: nothing of a bar in the file."""
    err = _stderr_of(COMMANDS[command](tmp_path), io.StringIO())
    assert not _has_bar(err), repr(err)


@pytest.mark.parametrize("command", ["global", "robust"])
def test_a_bar_when_stderr_is_a_terminal(tmp_path, command):
    """The other half of the rule (so the test above can see a bar): on a terminal, one is drawn."""
    assert _has_bar(_stderr_of(COMMANDS[command](tmp_path), _Terminal()))
    assert not _has_bar(_stderr_of([*COMMANDS[command](tmp_path), "--quiet"], _Terminal()))
