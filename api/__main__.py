"""`python -m liftplan`: the same as the `liftplan` command."""
import sys

from liftplan.planner.cli import main

sys.exit(main())
