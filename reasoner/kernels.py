"""Compiled kernels of the recording reader: a chunk's object poses put in place.

``place_objects`` puts the poses a chunk's lines give (whole rows and single
cells) in place, and ``forward_fill`` carries each pose forward to the lines
that leave it out (numba, compiled once and cached). The attribute stage's
kernels are in :mod:`.attributes.kernels`.
"""
from __future__ import annotations

from . import _numba_cache  # noqa: F401  (first: numba's cache folder, see there)

from numba import njit

__all__ = ["place_objects", "forward_fill"]


@njit(cache=True, error_model="numpy")
def place_objects(full_rows, full_pos, full_quat, cells, cell_pos, cell_quat, opos, oquat, given):
    """The reader's object poses of a chunk: whole rows and single cells put in place.

    ``cells`` are ``row * O + object``; ``given`` (n, O) is set where a pose
    was put. Places not given are left as they are (``forward_fill`` fills them).
    """
    O = opos.shape[1]
    given[:] = False
    for r in range(full_rows.shape[0]):
        row = full_rows[r]
        for o in range(O):
            for k in range(3):
                opos[row, o, k] = full_pos[r, o, k]
            for k in range(4):
                oquat[row, o, k] = full_quat[r, o, k]
            given[row, o] = True
    for c in range(cells.shape[0]):
        row = cells[c] // O
        o = cells[c] - row * O
        for k in range(3):
            opos[row, o, k] = cell_pos[c, k]
        for k in range(4):
            oquat[row, o, k] = cell_quat[c, k]
        given[row, o] = True


@njit(cache=True, error_model="numpy")
def forward_fill(opos, oquat, given, carry_pos, carry_quat):
    """Every pose not given repeats the one before it (``carry_*`` before the first row)."""
    n, O = given.shape
    for o in range(O):                  # the first row from the carry
        if n and not given[0, o]:
            opos[0, o] = carry_pos[o]
            oquat[0, o] = carry_quat[o]
    for row in range(1, n):             # then each row from the (filled) row before
        for o in range(O):
            if not given[row, o]:
                for k in range(3):
                    opos[row, o, k] = opos[row - 1, o, k]
                for k in range(4):
                    oquat[row, o, k] = oquat[row - 1, o, k]
