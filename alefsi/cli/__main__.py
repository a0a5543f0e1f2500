"""`python -m alefsi.cli ...` = the `alefsi` command."""
import sys

from alefsi.cli.main import main

sys.exit(main())
