"""The walking domains, one encoding for every layer: :class:`Domain` in code, its ``label`` in JSON.

The H-LIP alternates single support (SSP, seed Sec. II: the passive pendulum phase) and double
support (DSP, constant COM velocity); a robot controller also stands before its first step.
Integer values (logged arrays): SSP 0, DSP 1 (the H-LIP simulation's codes), STAND 2.
"""

from __future__ import annotations

from enum import IntEnum

__all__ = ["Domain"]


class Domain(IntEnum):
    """Support phase: ``SSP`` (one foot), ``DSP`` (both feet, walking), ``STAND`` (both, standing)."""

    SSP = 0
    DSP = 1
    STAND = 2

    @property
    def label(self) -> str:
        """JSON spelling: "ssp", "dsp" or "stand"."""
        return self.name.lower()
