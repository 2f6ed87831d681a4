import sys

from base.cli import run_main

sys.exit(run_main("fem.cli"))
