"""Stand-in for r3m (akolobov/r3m): PLEX imports its R3M class for isinstance checks on R3M-based
encoders; the paper's Meta-World instance uses robomimic's ResNet-18 instead."""
