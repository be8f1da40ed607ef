"""The Hydra jobs: one thin ``run(cfg)`` each, from a composed config to files and a table."""
