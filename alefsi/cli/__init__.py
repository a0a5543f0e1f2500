"""The `alefsi` command: argparse front ends; a failure becomes one line and an exit code here.
`main(argv)` is the entry point (alefsi.cli.app builds the parser)."""
import sys


def main(argv=None) -> int:
    """The `alefsi` command.  Without argv (the console script, `python -m alefsi.cli`) the process
    is the command: signals are handled from its first line (alefsi.cli.signals: Ctrl-C while the
    rest is still being imported is an interruption too; the shutdown after the command is not
    interrupted); main(argv) from a program leaves that program's signal handlers alone."""
    from alefsi.cli import signals           # standard library only: before anything else
    own = argv is None
    if own:
        signals.install()
    try:
        from alefsi.cli.app import main as _main
        code = _main(argv)
    except KeyboardInterrupt as exc:           # before the command's own handling was in place
        print("alefsi: interrupted", file=sys.stderr)
        code = signals.interrupted_code(exc)
    return signals.after_command(code) if own else code
