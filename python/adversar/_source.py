"""Turns the arguments of `parallel_env` and `VecEnv` into what the Rust module builds a scenario from.

Files are read here (the Rust core reads none); the map names of the project and generated maps
come from the extension. Every check of the contents is the core's.
"""

from __future__ import annotations

import json
import os
import re
from pathlib import Path
from typing import Any

from . import _adversar

#: The project's own maps by name: `training_room`, `map_a`, `map_b`.
MAPS: dict[str, str] = dict(_adversar.maps())


def resolve(
    scenario: str | os.PathLike | None,
    map: str | os.PathLike | None,
    adversaries: int,
    observation: str | None,
    seed: int | None,
    settings: dict[str, Any],
) -> tuple[str | None, str | None, int, str, int | None]:
    """The Rust constructor's arguments: scenario text, map text, adversaries, settings JSON, seed."""
    if scenario is not None and map is not None:
        raise ValueError("give a scenario or a map, not both")
    if scenario is None and map is None:
        map = "map_a"
    if observation is not None:
        settings = {**settings, "observation": observation}
    scenario_text = map_text = None
    if scenario is not None:
        scenario_text, map_text = _read_scenario(scenario)
    else:
        map_text = _map_text(map)
    return scenario_text, map_text, adversaries, json.dumps(settings), seed


def _map_text(map: str | os.PathLike) -> str:
    """A map by name, by path, or as text (anything with a line break)."""
    if isinstance(map, str) and map in MAPS:
        return MAPS[map]
    if isinstance(map, str) and "\n" in map:
        return map
    path = Path(map)
    if not path.is_file():
        raise FileNotFoundError(f"map {str(map)!r}: not one of {', '.join(MAPS)}, not a file, not map text")
    return path.read_text()


def _read_scenario(scenario: str | os.PathLike) -> tuple[str, str | None]:
    """A scenario file's text and, when it names its map by path, that map's text."""
    if isinstance(scenario, str) and ("\n" in scenario or scenario.lstrip().startswith("{")):
        return scenario, None
    path = Path(scenario)
    text = path.read_text()
    field = _map_field(text)
    map_text = (path.parent / field).read_text() if field is not None else None
    return text, map_text


def _map_field(text: str) -> str | None:
    """The `map` field of a scenario file, or None; a file that does not parse is left to the core."""
    if text.lstrip().startswith("{"):
        try:
            value = json.loads(text).get("map")
        except (ValueError, AttributeError):
            return None
        return value if isinstance(value, str) else None
    # A top-level TOML string key (the scenario format has no other `map`); the core parses the rest.
    found = re.search(r'^map\s*=\s*"([^"]*)"', text, re.MULTILINE)
    return found.group(1) if found else None
