"""The one exception base of cuesim_bridge, and its specific subclasses."""


class CueSimError(ValueError):
    """Base of every error this package raises on bad input (a ValueError, names what was wrong)."""


class ProtocolError(CueSimError):
    """A UDP packet that does not follow the cuesim_bridge packet format (see ``protocol``)."""


class LateCommandError(CueSimError):
    """A platform command that would change motion the emulator has already reported."""
