"""Shared settings of the Python tests: the maps every PettingZoo check runs on, and the repository root."""

from __future__ import annotations

from pathlib import Path

import adversar

#: The repository root (the tests read the native trace test's constant from it).
ROOT = Path(__file__).resolve().parents[2]

#: The training room, Map A and a map from the core's generator (`adversar map generate --seed 3`).
MAPS = {
    "training_room": "training_room",
    "map_a": "map_a",
    "generated": adversar.generate_map(3),
}
OBSERVATIONS = ["reference", "local", "memory"]
