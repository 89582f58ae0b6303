"""Where a compiled part of the package is: the installed extension, or a checkout's build.

The compiled parts (the IK's C++ tick, the active-set kernel in C) are plain shared
libraries loaded with ctypes. Each is looked for at an environment variable's path first
(to try another build), then beside its Python module, where ``pip install`` puts the
extension (``NAME`` + one of this interpreter's extension suffixes), then where the
checkout's own build script writes it (``native/*/build.sh``).
"""

import os
from importlib.machinery import EXTENSION_SUFFIXES
from pathlib import Path


def find_library(
    env_var: str, module_dir: Path, extension_name: str, checkout_library: Path
) -> Path | None:
    """The library's path, or None when it is not built.

    The first file of: ``$env_var``, the extension ``extension_name`` in ``module_dir``,
    ``checkout_library``.
    """
    candidates = []
    if os.environ.get(env_var):
        candidates.append(Path(os.environ[env_var]))
    candidates += [module_dir / f"{extension_name}{suffix}" for suffix in EXTENSION_SUFFIXES]
    candidates.append(checkout_library)
    return next((path for path in candidates if path.is_file()), None)
