"""A run's key: a hash of its full spec, so a resumed sweep knows what it has done.

Two runs with the same fields (whatever their order in the file) have the same key; any
change of any field, including the fixed ones, makes a new key.
"""

import hashlib
import json

#: Hex digits of the SHA-256 kept: 16 (64 bits) collide with odds ~1e-11 at 10^4 runs.
KEY_HEX_DIGITS = 16


def canonical(run: dict) -> str:
    """The run spec as JSON with sorted keys and no spaces: the text that is hashed."""
    return json.dumps(run, sort_keys=True, separators=(",", ":"), allow_nan=False)


def run_key(run: dict) -> str:
    """The run's key: the first :data:`KEY_HEX_DIGITS` hex digits of SHA-256(canonical)."""
    return hashlib.sha256(canonical(run).encode()).hexdigest()[:KEY_HEX_DIGITS]
