"""Imported by PLEX.envs.environments for robosuite environments, which the Meta-World runs never create."""
