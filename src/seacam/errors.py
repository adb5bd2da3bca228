"""The exception family of seacam.

Every error a user can cause is a :class:`SeacamError`; the command line turns it into
exit code 2 and one line naming what is wrong and where. Programming errors stay
ordinary Python exceptions.
"""

__all__ = ["SeacamError", "BadInputError", "NotObservableError"]


class SeacamError(Exception):
    """Base class of every error seacam raises on purpose."""


class BadInputError(SeacamError, ValueError):
    """An input (argument, file, field) is missing, malformed or out of range.

    Parameters
    ----------
    field : str
        What the user gave: at the command line the flag (``"--altitude-m"``,
        ``"--position altitude"``), in a file its field (``"lat_deg"``), in the library the
        parameter (``"altitude_m"``).
    problem : str
        What is wrong with it, including the bad value, e.g. ``"must be > 0, got -3"``.
    where : str, optional
        The file (and line) the field came from, if any.
    """

    def __init__(self, field: str, problem: str, where: str | None = None):
        self.field = field
        self.problem = problem
        self.where = where
        location = f"{where}: " if where else ""
        super().__init__(f"{location}{field}: {problem}")


class NotObservableError(SeacamError):
    """The data do not determine the quantity asked for (e.g. yaw over open sea)."""
