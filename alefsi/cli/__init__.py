"""The `alefsi` command: argparse front ends; a failure becomes one line and an exit code here."""
