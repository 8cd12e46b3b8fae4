"""The error a user sees when the configuration is wrong (raised before anything runs)."""


class ConfigError(ValueError):
    """The configuration is invalid; the message names key, value and what is allowed."""
