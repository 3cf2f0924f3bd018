"""protoimpact: collisions between protoplanets.

SPH with tree self-gravity (a Rust engine) and the aggregate analysis of
Nouda, Emori & Nakazawa (2009, Earth Planets Space 61).  Internal units are
G = M_earth = R_earth = 1 (see :mod:`protoimpact.units`).
"""

from importlib.metadata import PackageNotFoundError, version as _version

try:
    __version__ = _version("protoimpact")
except PackageNotFoundError:  # running from a source tree without installing
    __version__ = "0+unknown"

__all__ = ["__version__"]
