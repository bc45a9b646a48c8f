"""What the core does without an extra: says which one to install.

The core installs what a real rig needs; the simulation (``[sim]``), the plots (``[plot]``), the
benches (``[bench]``), the cluster (``[cluster]``) and the hardware drivers' libraries are extras.
A plugin declares what it needs in ``TACFRAME_REQUIRES`` (tacframe/plugins.py); core code that
needs an extra imports it through :func:`require`.
"""
from __future__ import annotations

import importlib
from types import ModuleType

from tacframe.errors import UsageError


def require(module: str, extra: str) -> ModuleType:
    """Import ``module``, or fail with a message naming the extra that installs it."""
    try:
        return importlib.import_module(module)
    except ImportError:
        raise UsageError(f"this needs the {module.split('.')[0]} package: pip install "
                         f"'tacframe[{extra}]'") from None
