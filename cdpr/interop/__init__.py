"""Robots from and to other CDPR tools: CASPR model XML and WireX ``.wcrfx`` files."""

from cdpr.interop.caspr import read_caspr, write_caspr
from cdpr.interop.common import ImportDefaultWarning
from cdpr.interop.wirex import read_wcrfx, write_wcrfx

__all__ = ["ImportDefaultWarning", "read_caspr", "read_wcrfx", "write_caspr", "write_wcrfx"]
