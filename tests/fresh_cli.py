"""Many ``fsjf`` command lines in one fresh interpreter: each one's exit status, stdout and
stderr, as ``subprocess.run`` would give them, for the price of a single start-up.

A test of a refusal (exit 2, one line on stderr, no traceback) wants a process that pytest
has not touched: the interpreter's default warning filters, nothing captured, nothing
monkeypatched.  Starting one ``python -m fsjf`` per command line costs the imports each
time (seconds); :func:`run_fresh` starts one interpreter, which runs every command line in
turn through ``fsjf.cli.main`` exactly as ``python -m fsjf`` does (``sys.exit(main())``),
with file descriptors 1 and 2 redirected to files of their own for each command line, so
that whatever reaches them (Python's ``print``, a warning, a C extension's output, a
traceback) is that command line's stdout or stderr.  An exception that escapes ``main`` is
printed as the interpreter would print it (a ``Traceback``) with exit status 1.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import tempfile
from pathlib import Path

_DRIVER = r"""
import json, os, sys, traceback, warnings


def redirected(out_path, err_path, run):
    # run() with file descriptors 1 and 2 on files of their own; its exit status
    sys.stdout.flush(); sys.stderr.flush()
    saved = os.dup(1), os.dup(2)
    with open(out_path, "wb") as out, open(err_path, "wb") as err:
        os.dup2(out.fileno(), 1); os.dup2(err.fileno(), 2)
        try:
            try:
                raise SystemExit(run())
            except SystemExit as exc:  # what sys.exit(main()) makes of it
                code = exc.code
                if code is None or isinstance(code, int):
                    status = code or 0
                else:
                    print(code, file=sys.stderr)
                    status = 1
        except BaseException:
            traceback.print_exc()
            status = 1
        sys.stdout.flush(); sys.stderr.flush()
        os.dup2(saved[0], 1); os.dup2(saved[1], 2)
        os.close(saved[0]); os.close(saved[1])
    return status


def prelude():
    # what every `python -m fsjf` does before it runs a command: import fsjf.cli, build the parser
    from fsjf.cli import get_argument_parser

    get_argument_parser()
    return 0


def one(argv):
    from fsjf.cli import main

    sys.argv = ["fsjf", *argv]
    with warnings.catch_warnings():  # a fresh registry: each warning shows as in a new process
        return main(argv)


request = json.loads(sys.stdin.read())
os.chdir(request["cwd"])
sys.argv = ["fsjf"]
results = [redirected(request["prelude_out"], request["prelude_err"], prelude)]
for case in request["cases"]:
    results.append(redirected(case["out"], case["err"], lambda: one(case["argv"])))
print(json.dumps(results))
"""


def run_fresh(
    command_lines: list[list[str]], cwd: str | os.PathLike | None = None, timeout: float = 600.0
) -> list[subprocess.CompletedProcess]:
    """``subprocess.run([sys.executable, "-m", "fsjf", *argv], capture_output=True, text=True)``
    for every ``argv`` of ``command_lines``, in that order, in one fresh interpreter.

    ``cwd``: the working directory of every command line (default: this process's).
    ``timeout`` [s]: for all of them together.  Raises ``RuntimeError`` if the
    interpreter itself fails (not a command line: their failures are their statuses).
    """
    cwd = str(Path.cwd() if cwd is None else cwd)
    with tempfile.TemporaryDirectory(prefix="fsjf-fresh-cli-") as folder:
        request = {
            "cwd": cwd,
            "prelude_out": f"{folder}/prelude.out",
            "prelude_err": f"{folder}/prelude.err",
            "cases": [
                {"argv": list(argv), "out": f"{folder}/{k}.out", "err": f"{folder}/{k}.err"}
                for k, argv in enumerate(command_lines)
            ],
        }
        proc = subprocess.run(
            [sys.executable, "-c", _DRIVER],
            input=json.dumps(request),
            capture_output=True,
            text=True,
            check=False,
            cwd=cwd,
            timeout=timeout,
        )
        if proc.returncode != 0 or proc.stderr:
            raise RuntimeError(f"the fresh interpreter failed ({proc.returncode}): {proc.stderr}")
        prelude_status, *statuses = json.loads(proc.stdout.splitlines()[-1])
        # what the start-up wrote is in every command line's output, as in its own process
        prelude_out = Path(request["prelude_out"]).read_text()
        prelude_err = Path(request["prelude_err"]).read_text()
        if prelude_status != 0:
            raise RuntimeError(f"importing fsjf.cli failed ({prelude_status}): {prelude_err}")
        return [
            subprocess.CompletedProcess(
                [sys.executable, "-m", "fsjf", *case["argv"]],
                status,
                prelude_out + Path(case["out"]).read_text(),
                prelude_err + Path(case["err"]).read_text(),
            )
            for case, status in zip(request["cases"], statuses, strict=True)
        ]
