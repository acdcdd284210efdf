"""Progress on a terminal (issue 12): long runs show it when stderr is a
terminal, nothing extra in pipes or with --quiet, and the output is the same.

Run by ctest (cli_progress) with Debian's python3:
    SEMFORM_BIN=build/apps/semform python3 tests/cli/test_progress.py
"""

import os
import pty
import subprocess
import sys

BIN = os.environ["SEMFORM_BIN"]
SRC = os.environ["SEMFORM_SOURCE_DIR"]
ARGS = [BIN, "validate-class", os.path.join(SRC, "examples", "classes", "standard.json"), "SweptRib",
        "--samples", "8", "--threads", "1"]


def on_terminal(args):
    """Runs args with stdout and stderr on a pseudo-terminal; what it printed."""
    pid, fd = pty.fork()
    if pid == 0:
        os.execv(args[0], args)
    out = b""
    while True:
        try:
            chunk = os.read(fd, 65536)
        except OSError:  # the child closed the terminal
            break
        if not chunk:
            break
        out += chunk
    _, status = os.waitpid(pid, 0)
    return os.waitstatus_to_exitcode(status), out.decode()


def main():
    piped = subprocess.run(ARGS, capture_output=True, text=True)
    assert piped.returncode == 0, piped.stderr
    assert piped.stderr == "", repr(piped.stderr)  # no progress into a pipe
    code, tty = on_terminal(ARGS)
    assert code == 0, tty
    assert "semform: validating samples 0/8" in tty, repr(tty)
    assert "\r\x1b[K" in tty, repr(tty)  # the line is erased when the stage ends
    # The answer itself is unchanged (the terminal turns \n into \r\n).
    assert tty.replace("\r\n", "\n").endswith(piped.stdout), (repr(tty), repr(piped.stdout))
    code, quiet = on_terminal(ARGS + ["--quiet"])
    assert code == 0 and quiet == "", repr(quiet)
    print("progress: terminal, pipe and --quiet as expected")


if __name__ == "__main__":
    sys.exit(main())
