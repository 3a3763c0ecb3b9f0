"""The `hpfvva` command's entry point, outside the hpfvva package so that importing it takes no time: a Ctrl-C
while the package and its libraries load (about 0.8 s) ends the command with its one line, not a traceback."""

import sys


def main() -> int | None:
    try:
        from hpfvva.cli.main import cli

        return cli()
    except KeyboardInterrupt:  # before any output folder is begun (the runs' own Ctrl-C is answered in the CLI)
        sys.stderr.write("hpfvva: interrupted; no output was written\n")
        sys.stderr.flush()
        raise SystemExit(1) from None
