"""The one exception family users see: the CLI prints its message as a single line and exits 2."""


class UserError(Exception):
    """Bad input that the user can fix; the message says what to do."""


class MapSpecError(UserError):
    """A map description is invalid or unknown."""


class NetworkError(UserError):
    """A SUMO network could not be built or read."""
