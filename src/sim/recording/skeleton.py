"""The robot drawn as lines: its kinematic chains through the link origins.

The chains are read from the body names of the trajectory's ``link_names``, not from a
model: a numbered family ``<family>_<i>[_link]`` (Talos: ``leg_left_1_link`` ..
``leg_left_6_link``, ``arm_right_1_link`` .., ``torso_1_link``, ``head_2_link``) is one
chain in the order of ``i``; legs hang from the base and end at the sole of their side,
arms hang from the last torso link and end at the gripper of their side, the head
sits on the last torso link and the torso on the base. A family of another name is a
chain of its own; names with no number join no chain. Nothing found, nothing drawn.
"""

import re
from collections.abc import Sequence

import numpy as np

NUMBERED = re.compile(r"^(?P<family>[A-Za-z_]*?[A-Za-z])_(?P<i>\d+)(?:_link)?$")
BASE_NAMES = ("base_link", "base", "pelvis", "root")
SIDES = ("left", "right")


def chains(names: Sequence[str]) -> list[list[int]]:
    """Indices into ``names`` of each kinematic chain, root first.

    Args:
        names: the link (MuJoCo body) names, as in the trajectory's ``link_names``.

    Returns:
        One list of at least two link indices per chain.
    """
    names = [str(name) for name in names]
    families: dict[str, list[tuple[int, int]]] = {}
    for j, name in enumerate(names):
        match = NUMBERED.match(name)
        if match:
            families.setdefault(match["family"], []).append((int(match["i"]), j))
    members = {family: [j for _, j in sorted(links)] for family, links in families.items()}
    base = next((names.index(n) for n in BASE_NAMES if n in names), None)
    torso = members.get("torso", [])
    chest = torso[-1] if torso else base
    found = []
    for family, links in members.items():
        side = next((s for s in SIDES if s in family), None)
        root, tip = None, None
        if family.startswith("leg"):
            root, tip = base, _named(names, "sole", side)
        elif family.startswith("arm"):
            root, tip = chest, _named(names, "gripper", side)
        elif family.startswith("head"):
            root = chest
        elif family == "torso":
            root = base
        chain = [j for j in (root, *links, tip) if j is not None]
        if len(chain) >= 2:
            found.append(chain)
    return found


def _named(names: list[str], word: str, side: str | None) -> int | None:
    """The first name holding ``word`` (and ``side``, if given)."""
    return next((j for j, n in enumerate(names) if word in n and (side is None or side in n)), None)


def side_of(chain: list[int], names: Sequence[str]) -> int | None:
    """0 for a left chain, 1 for a right one, None for the centre (by its last link's name)."""
    last = str(names[chain[-1]])
    return next((s for s, side in enumerate(SIDES) if side in last), None)


def padded(chain_list: list[list[int]]) -> np.ndarray:
    """(C, M) link indices, each chain padded to the longest by repeating its tip.

    A repeated point draws nothing more, and equal lengths let every tick's strips go
    to rerun as one (n C, M, 3) array.
    """
    longest = max(len(chain) for chain in chain_list)
    return np.array([chain + chain[-1:] * (longest - len(chain)) for chain in chain_list])


def strips(positions: np.ndarray, index: np.ndarray) -> np.ndarray:
    """The chains' points at every tick.

    Args:
        positions: (n, L, 3) link positions in the world [m].
        index: (C, M) from :func:`padded`.

    Returns:
        (n C, M, 3): tick 0's C strips, then tick 1's, ...
    """
    n = positions.shape[0]
    return positions[:, index, :].reshape(n * index.shape[0], index.shape[1], 3)
