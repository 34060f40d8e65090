"""The one exception family users see: the CLI prints its message as a single line and exits 2."""

import argparse


class UserError(Exception):
    """Bad input that the user can fix; the message says what to do."""


class MapSpecError(UserError):
    """A map description is invalid or unknown."""


class NetworkError(UserError):
    """A SUMO network could not be built or read."""


class ArgumentParser(argparse.ArgumentParser):
    """argparse that reports bad arguments as one line (no usage dump) and exits 2."""

    def error(self, message: str):
        self.exit(2, f"{self.prog}: error: {message}\n")
