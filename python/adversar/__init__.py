"""AdverSAR search and rescue for Python: a PettingZoo parallel environment over the Rust core.

`parallel_env(...)` is PettingZoo's `ParallelEnv`; `VecEnv` is the fast path (N environments per
call, NumPy arrays in and out). Both run the core's environment, so rewards, observations and
flow time are exactly those of the `adversar` CLI and the web page.
"""

from __future__ import annotations

from . import _adversar
from ._adversar import AdversarError, generate_map, stream_seed
from ._source import MAPS
from .evaluate import evaluate, load_trajectory
from .parallel import AdversarEnv, parallel_env
from .policy import BaselinePolicy, LearnedPolicy
from .vector import VecEnv, VecStep

__version__ = _adversar.__version__
__all__ = [
    "MAPS",
    "AdversarEnv",
    "AdversarError",
    "BaselinePolicy",
    "LearnedPolicy",
    "VecEnv",
    "VecStep",
    "evaluate",
    "load_trajectory",
    "generate_map",
    "parallel_env",
    "stream_seed",
]
