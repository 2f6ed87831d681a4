import sys

from lumped.cliutil import run_main

sys.exit(run_main("fem.cli"))
