"""The `alefsi` command: argparse front ends; a failure becomes one line and an exit code here.
`main(argv)` is the entry point (alefsi.cli.app builds the parser)."""


def main(argv=None) -> int:
    """The `alefsi` command (the console script's entry point)."""
    from alefsi.cli.app import main as _main
    return _main(argv)
