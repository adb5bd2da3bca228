"""seacam: the camera of a small unmanned aircraft at sea as a measuring instrument."""

__version__ = "0.1.0"

from seacam.errors import SeacamError, BadInputError

__all__ = ["__version__", "SeacamError", "BadInputError"]
