"""Checks for the simulated world's list parameters (obstacles, disturbances), engine-free: each
raises a ConfigError naming the dotted key, so ``tacframe check`` reports the file's line."""
from __future__ import annotations

import math

from tacframe.errors import ConfigError
from tacframe.params import did_you_mean


def number(value, key: str, positive: bool = False, nonnegative: bool = False) -> float:
    if value is None:
        raise ConfigError("missing", key=key)
    if isinstance(value, bool) or not isinstance(value, (int, float)) or math.isnan(value):
        raise ConfigError(f"expected a number, got {value!r}", key=key)
    if positive and not value > 0:
        raise ConfigError(f"expected a positive number, got {value!r}", key=key)
    if nonnegative and value < 0:
        raise ConfigError(f"expected a number >= 0, got {value!r}", key=key)
    if math.isinf(value) and not (nonnegative or positive):
        raise ConfigError(f"expected a finite number, got {value!r}", key=key)
    return float(value)


def vec3(value, key: str, positive: bool = False) -> list[float]:
    if value is None:
        raise ConfigError("missing: three numbers", key=key)
    if not isinstance(value, (list, tuple)) or len(value) != 3:
        raise ConfigError(f"expected three numbers, got {value!r}", key=key)
    out = [number(x, f"{key}.{i}", positive=positive) for i, x in enumerate(value)]
    if any(math.isinf(x) for x in out):
        raise ConfigError(f"expected finite numbers, got {value!r}", key=key)
    return out


def mapping(value, key: str, what: str) -> dict:
    if not isinstance(value, dict):
        raise ConfigError(f"{what} is a mapping, got {value!r}", key=key)
    return value


def only(d: dict, known, key: str, what: str) -> None:
    """Reject a key ``d`` has that ``known`` lacks, with a did-you-mean."""
    for k in d:
        if k not in known:
            raise ConfigError(f"unknown key for {what}{did_you_mean(str(k), known)}; keys: "
                              f"{', '.join(sorted(known))}", key=f"{key}.{k}")


def choice(value, choices, key: str, what: str) -> str:
    if value not in choices:
        raise ConfigError(f"unknown {what} {value!r}{did_you_mean(str(value), choices)}; "
                          f"{what}s: {', '.join(choices)}", key=key)
    return value
