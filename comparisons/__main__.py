if __name__ == "__main__":  # not when a spawned worker re-imports the main module
    from base.startup import main  # first: signals, the environment (before the heavy imports)

    main("comparisons.cli")
