"""Stand-in for wandb: PLEX logs to it only with --log_to_wandb, which the paper's scripts do not pass."""
