from base.startup import main  # first: signals, the environment (before the heavy imports)

main("lumped.cli")
