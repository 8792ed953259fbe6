"""Errors that the CLI turns into one clear line and exit status 2."""


class AltruismError(Exception):
    """A problem with the user's input (config, file, model) rather than a bug."""


class ConfigError(AltruismError):
    """A config key, type or value is wrong; the message names the key and the file."""


class ModelError(AltruismError):
    """An MJCF file is missing, malformed or lacks an element the game needs."""


class RunFolderError(AltruismError):
    """A run folder is missing, unreadable or does not match what was asked."""
