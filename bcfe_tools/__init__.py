"""bcfe: bounded compensation with friction estimation for geared robot arms.

Layers (dependencies point one way, see shared DESIGN.md):
``robot`` → ``friction`` / ``plant`` / ``control`` → ``identify`` / ``bounds`` → ``scenarios``.
"""
from bcfe_tools.errors import BcfeError

__all__ = ["BcfeError"]
__version__ = "0.1.0"
