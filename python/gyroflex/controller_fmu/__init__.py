"""The steering-law controller of examples/python/steering_law.py as its own
FMI 2.0 co-simulation FMU (PythonFMU), for the SSP package `gyroflex ssp`
writes (docs/control.md, "The controller as an FMU and an SSP package")."""

from .build import build, controller_config

__all__ = ["build", "controller_config"]
