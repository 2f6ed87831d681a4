import sys

from base.cli import run_main

if __name__ == "__main__":  # not when a spawned worker re-imports the main module
    sys.exit(run_main("comparisons.cli"))
