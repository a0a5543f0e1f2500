"""`python -m alefsi.cli ...` = the `alefsi` command."""
import sys

from alefsi.cli import main

sys.exit(main())
