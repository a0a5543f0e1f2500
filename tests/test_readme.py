"""README's commands stay true: every `$A ...` line of its example block parses with the CLI's own
parser (flags, choices, counts), so a renamed flag or choice cannot leave a dead command there."""
import re
import shlex
from pathlib import Path

import pytest

from alefsi.cli.app import build_parser

README = Path(__file__).resolve().parents[1] / "README.md"


def _commands() -> list:
    text = README.read_text()
    block = text.split("## One example per command", 1)[1].split("```python", 1)[0]
    env = dict(re.findall(r'^(\w+)="([^"]*)"$', block, flags=re.M))
    lines, joined = [], ""
    for line in block.splitlines():
        joined += line.rstrip("\\").strip() + " " if line.rstrip().endswith("\\") else line
        if line.rstrip().endswith("\\"):
            continue
        cmd = joined.split(" #", 1)[0].strip() if not joined.strip().startswith("#") else ""
        joined = ""
        m = re.search(r"\$A (.*)$", cmd)
        if m:
            args = m.group(1)
            for k, v in env.items():
                args = args.replace(f"${k}", v)
            lines.append(shlex.split(args))
    return lines


def test_readme_has_its_examples():
    assert len(_commands()) >= 20


@pytest.mark.parametrize("argv", _commands(), ids=lambda a: " ".join(a[:3]))
def test_readme_command_parses(argv):
    if argv == ["--version"]:
        return
    try:
        build_parser().parse_args(argv)
    except SystemExit as exc:                   # argparse's refusal
        pytest.fail(f"README command does not parse (exit {exc.code}): alefsi {' '.join(argv)}")
