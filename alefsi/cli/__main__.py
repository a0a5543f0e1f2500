"""`python -m alefsi.cli ...` = the `alefsi` command."""
import sys

from alefsi.cli.app import main

sys.exit(main())
