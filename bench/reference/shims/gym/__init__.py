"""Stand-in for gym: PLEX's environment wrappers subclass gym.Env; the harness creates no environment."""


class Env:
    pass
