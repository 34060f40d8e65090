"""``NAME=VALUE,...`` options of the command line (``--set``, ``--crowd``): the fields of a
configuration dataclass, given as numbers, true/false or text."""
from __future__ import annotations

from sumo_scenarios import UserError


def parse_settings(spec: str, flag: str) -> dict[str, int | float | bool | str]:
    """``spec`` ("a=1,b=true,c=text") as {name: value}; ``flag`` names the option in the error."""
    settings = {}
    for part in spec.split(","):
        name, eq, text = (x.strip() for x in part.partition("="))
        if not (name and eq and text):
            raise UserError(f"{flag} {spec!r}: use NAME=VALUE,NAME=VALUE")
        settings[name] = _parse_value(text)
    return settings


def _parse_value(text: str) -> int | float | bool | str:
    for kind in (int, float):
        try:
            return kind(text)
        except ValueError:
            pass
    return {"true": True, "false": False}.get(text.lower(), text)
