"""gyroflex from Python: find the `gyroflex` command, package FMUs with it,
and run Monte-Carlo campaigns of those FMUs on Dask (`gyroflex.campaign`).

The `gyroflex` executable itself is installed by `scripts/install.sh PREFIX`;
this package finds it through `$GYROFLEX_BIN`, then `PATH`, then
`sys.prefix/bin` (see `find_executable`).
"""

from .executable import GyroflexNotFound, build_fmu, find_executable

__all__ = ["GyroflexNotFound", "build_fmu", "find_executable"]
__version__ = "0.1.0"
