"""The scanning frame path: frame lines read straight from the file's bytes into a chunk's arrays.

A compiled kernel (numba, compiled once and cached) walks a buffer of
whole lines and, for each frame line that has the usual shape, writes its
time, hand poses, grips and object poses into the arrays of a
:class:`~.chunks.Columns`, without making a Python object per number. The
other fields (``held``, ``contacts``, ``connectable``, ``events``,
``truth``) are only located: the kernel notes where each value's JSON
starts and ends, and whether it is the same text as the frame before's, so
:class:`FrameScanner` decodes each distinct value once, with the same
msgspec types and checks as the block decoder of :mod:`.fast`.

The kernel reads a strict subset of JSON: a frame is one object whose keys
are the format's (any order, each once, no escapes in them), hands and
objects are the header's, vectors are arrays of 3 or 4 numbers. Numbers
become the very floats a correctly rounding decoder gives (msgspec's, and
Python's ``float``): exactly (one rounding of exact operands) when they
have at most 15 or so digits, else by the Eisel-Lemire method with a 128-bit
table of powers of five, and in the rare cases where that cannot decide, not
at all. Whatever it does not read (an unknown field, an escaped key, a
number it cannot convert, a line that is not JSON, a field of the wrong
kind) stops it at that line, which then goes to the block and line paths
(:mod:`.lines`): so every error and every value is theirs.

Only a file's bytes are scanned (:func:`~.lines.chunks_of_buffers`, which
:func:`~.reader.open_recording` uses); lines given as an iterable
(:func:`~.lines.iter_chunks`) are read by the msgspec paths alone, which is
how the tests compare the two.
"""
from __future__ import annotations

from .. import _numba_cache  # noqa: F401  (first: numba's cache folder, see there)

import math

import msgspec
import numpy as np
from llvmlite import ir
from numba import njit, types
from numba.extending import intrinsic

from ..records import Header
from .errors import BadField
from .fast import cached, field_decoders
from .names import HeaderNames

__all__ = ["FrameScanner", "parse_number", "END", "FULL", "STOPPED", "FIELDS"]

#: What :func:`scan_frames` did: read to the end of the buffer, filled the chunk, stopped at a line.
END, FULL, STOPPED = 0, 1, 2
#: The located fields, in the order of the kernel's ``span`` columns.
FIELDS = ("held", "contacts", "connectable", "events", "truth")
_HELD, _CONTACTS, _CONNECTABLE, _EVENTS, _TRUTH = range(5)
#: A located field's start when the frame gives ``null`` or leaves it out, and when events are ``[]``.
_NONE, _EMPTY = -1, -2

# ---------------------------------------------------------------------------- memory
#
# The kernels read the buffer (and the name tables) through their address:
# a numba function that takes an array counts references to it on every
# call, which would cost more than reading the number it is called for.


@intrinsic
def _u8(typingctx, addr, i):
    """The byte at ``addr + i``."""
    def codegen(context, builder, signature, args):
        a, k = args
        return builder.load(builder.inttoptr(builder.add(a, k), ir.IntType(8).as_pointer()))
    return types.uint8(types.intp, types.intp), codegen


@intrinsic
def _i64(typingctx, addr, i):
    """The int64 at index ``i`` of the array at ``addr``."""
    def codegen(context, builder, signature, args):
        a, k = args
        p = builder.inttoptr(a, ir.IntType(64).as_pointer())
        return builder.load(builder.gep(p, [k]))
    return types.int64(types.intp, types.intp), codegen


# ---------------------------------------------------------------------------- numbers

_M32 = np.uint64(0xFFFFFFFF)
_S32 = np.uint64(32)
_ONE = np.uint64(1)
_ZERO = np.uint64(0)
_TEN = np.uint64(10)
_MAX = np.uint64(0xFFFFFFFFFFFFFFFF)
_TOP = np.uint64(1 << 63)
_TWO53 = np.uint64(1 << 53)
_TWO52 = np.uint64(1 << 52)
_Q_MIN, _Q_MAX = -342, 308


def _powers_of_five():
    """5**q for q in [-342, 308] as a 128-bit T (2**127 <= T < 2**128, rounded down) and e with
    5**q ~ T * 2**(e - 127): the table the Eisel-Lemire method multiplies by."""
    n = _Q_MAX - _Q_MIN + 1
    hi, lo, e2 = np.empty(n, np.uint64), np.empty(n, np.uint64), np.empty(n, np.int64)
    for i, q in enumerate(range(_Q_MIN, _Q_MAX + 1)):
        if q >= 0:
            p = 5 ** q
            b = p.bit_length()
            t = p << (128 - b) if b <= 128 else p >> (b - 128)
            e = b - 1
        else:
            d = 5 ** -q
            b = d.bit_length()
            t = (1 << (127 + b)) // d            # 1/d lies between 2**-b and 2**(1-b)
            e = -b
        hi[i], lo[i], e2[i] = t >> 64, t & ((1 << 64) - 1), e
    return hi, lo, e2


_P5_HI, _P5_LO, _P5_E = _powers_of_five()
_EXACT = np.array([10.0 ** k for k in range(23)])      # exactly representable powers of ten


@njit(cache=True, inline="always")
def _mul64(a, b):
    """The 128-bit product of two uint64: (high, low)."""
    a0, a1 = a & _M32, a >> _S32
    b0, b1 = b & _M32, b >> _S32
    p00, p01, p10, p11 = a0 * b0, a0 * b1, a1 * b0, a1 * b1
    mid = (p00 >> _S32) + (p01 & _M32) + (p10 & _M32)
    return p11 + (p01 >> _S32) + (p10 >> _S32) + (mid >> _S32), (mid << _S32) | (p00 & _M32)


@njit(cache=True)
def _lemire(w, q):
    """w * 10**q (w > 0, a uint64) correctly rounded; (ok, value), ok False where it cannot tell.

    The product of w with the table's 5**q is exact to within less than
    one unit of its middle 64 bits, and the table rounds down; so the
    product is short of the true value by less than that, and the rounding
    is certain unless the bits below the rounding bit are all zeros or all
    ones down to there (a tie, or too close to one), where it gives up.
    Subnormal and infinite results give up too.
    """
    if q < _Q_MIN or q > _Q_MAX:
        return False, 0.0
    i = q - _Q_MIN
    lz = 0
    wn = w
    while (wn & _TOP) == _ZERO:
        wn = wn << _ONE
        lz += 1
    h1, l1 = _mul64(wn, _P5_HI[i])
    h2, _ = _mul64(wn, _P5_LO[i])
    m = l1 + h2
    h = h1 + (_ONE if m < l1 else _ZERO)
    shift = 10 if (h >> np.uint64(63)) == _ONE else 9
    below_mask = (_ONE << np.uint64(shift)) - _ONE
    below = h & below_mask
    if (below == _ZERO and m == _ZERO) or (below == below_mask and m == _MAX):
        return False, 0.0
    m53 = ((h >> np.uint64(shift)) + _ONE) >> _ONE
    e2 = shift + 2 - lz + _P5_E[i] + q
    if m53 == _TWO53:
        m53 = _TWO52
        e2 += 1
    if e2 < -1074 or e2 > 971:
        return False, 0.0
    return True, math.ldexp(float(m53), e2)


@njit(cache=True)
def _number(a, i, end):
    """A JSON number at byte ``i`` of the buffer at ``a``, as msgspec decodes it into a float.

    Returns ``(status, value, i after it)``: status 0 read, 1 not a JSON
    number, 2 a number this kernel does not convert (more than 19
    significant digits, out of range, or too close to a tie). An integer
    is its value (so ``-0`` is 0.0, as msgspec has it); anything else the
    correctly rounded double.
    """
    neg = False
    if i < end and _u8(a, i) == 45:                     # -
        neg = True
        i += 1
    if i >= end:
        return 1, 0.0, i
    c = _u8(a, i)
    w = _ZERO
    nd = 0                      # significant digits in w
    q = 0                       # decimal exponent of w's last digit
    lost = False                # a nonzero digit did not fit in w
    if c == 48:                                         # 0
        i += 1
        if i < end and 48 <= _u8(a, i) <= 57:
            return 1, 0.0, i                            # no leading zeros in JSON
    elif 49 <= c <= 57:
        while i < end:
            d = _u8(a, i)
            if d < 48 or d > 57:
                break
            if nd < 19:
                w = w * _TEN + np.uint64(d - 48)
                nd += 1
            else:
                q += 1
                if d != 48:
                    lost = True
            i += 1
    else:
        return 1, 0.0, i
    integer = True
    if i < end and _u8(a, i) == 46:                     # .
        integer = False
        i += 1
        if i >= end or not 48 <= _u8(a, i) <= 57:
            return 1, 0.0, i
        while i < end:
            d = _u8(a, i)
            if d < 48 or d > 57:
                break
            if nd == 0 and d == 48:
                q -= 1                                  # leading zeros of the fraction
            elif nd < 19:
                w = w * _TEN + np.uint64(d - 48)
                nd += 1
                q -= 1
            elif d != 48:
                lost = True
            i += 1
    if i < end and (_u8(a, i) == 101 or _u8(a, i) == 69):      # e E
        integer = False
        i += 1
        eneg = False
        if i < end and (_u8(a, i) == 43 or _u8(a, i) == 45):
            eneg = _u8(a, i) == 45
            i += 1
        if i >= end or not 48 <= _u8(a, i) <= 57:
            return 1, 0.0, i
        e = 0
        while i < end:
            d = _u8(a, i)
            if d < 48 or d > 57:
                break
            if e < 100000:
                e = e * 10 + (d - 48)
            i += 1
        q += -e if eneg else e
    if lost:
        return 2, 0.0, i
    if w == _ZERO:
        return 0, (-0.0 if neg and not integer else 0.0), i
    if integer:
        if q != 0:
            return 2, 0.0, i                            # an integer of more than 19 digits
        v = float(w)                                    # msgspec: the integer, as a float
        return 0, (-v if neg else v), i
    while q < 0 and w % _TEN == _ZERO:                  # 1.50 is 15e-1
        w = w // _TEN
        q += 1
    # a value that is an integer of 64 bits (1.25e2 is 125, 9219400133398536.0 is
    # 9219400133398536): the integer exactly, then one rounding, the correct one
    wi, qi = w, q
    while 0 < qi and wi <= _MAX // _TEN:
        wi = wi * _TEN
        qi -= 1
    if qi == 0:
        v = float(wi)
        return 0, (-v if neg else v), i
    if w <= _TWO53 and -22 <= q <= 22:                  # exact operands, one rounding
        v = float(w) * _EXACT[q] if q >= 0 else float(w) / _EXACT[-q]
        return 0, (-v if neg else v), i
    ok, v = _lemire(w, q)
    if not ok:
        return 2, 0.0, i
    return 0, (-v if neg else v), i


@njit(cache=True)
def parse_number(buf, i, end):
    """:func:`_number` of the bytes ``buf`` (a uint8 array): ``(status, value, i after it)``."""
    return _number(buf.ctypes.data, i, end)


# ---------------------------------------------------------------------------- JSON pieces

_FRAME_KEYS = (b"t", b"hands", b"objects", b"held", b"contacts", b"connectable", b"events", b"truth")
_K_T, _K_HANDS, _K_OBJECTS = 0, 1, 2          # then the located fields, in FIELDS order
_POSE_KEYS = (b"pos", b"quat", b"grip")
#: Where each set of names starts in the scanner's name table: frame keys, pose keys, then the
#: header's hands and objects.
_FRAME_AT, _POSE_AT, _HANDS_AT = 0, len(_FRAME_KEYS), len(_FRAME_KEYS) + len(_POSE_KEYS)
#: What each located field's value must start with: { for held and truth, [ for the others.
_OPEN = (123, 91, 91, 91, 123)


def _names_table(names):
    """Names as one byte array and their offsets (one more than there are names)."""
    data = b"".join(names)
    off = np.zeros(len(names) + 1, np.int64)
    off[1:] = np.cumsum([len(n) for n in names])
    return np.frombuffer(data + b"\0", np.uint8).copy(), off


@njit(cache=True, inline="always")
def _ws(a, i, end):
    """The first position at or after ``i`` that is not JSON white space (a line holds no newline)."""
    while i < end:
        c = _u8(a, i)
        if c != 32 and c != 9 and c != 13 and c != 10:
            return i
        i += 1
    return i


@njit(cache=True)
def _same_name(a, ks, ke, names, off, j):
    """Whether ``buf[ks:ke]`` is name ``j`` of the table at ``names``/``off``."""
    s = _i64(off, j)
    n = ke - ks
    if _i64(off, j + 1) - s != n:
        return False
    for k in range(n):
        if _u8(names, s + k) != _u8(a, ks + k):
            return False
    return True


@njit(cache=True)
def _lookup(a, ks, ke, names, off, first, count):
    """The index (from ``first``) among names ``first`` to ``first + count`` of ``buf[ks:ke]``, or -1."""
    for j in range(count):
        if _same_name(a, ks, ke, names, off, first + j):
            return j
    return -1


@njit(cache=True)
def _fnv(a, ks, ke):
    """FNV-1a hash of ``buf[ks:ke]`` (as :func:`_fnv_py` computes it)."""
    h = np.uint64(14695981039346656037)
    for k in range(ks, ke):
        h = (h ^ np.uint64(_u8(a, k))) * np.uint64(1099511628211)
    return h


def _fnv_py(b: bytes) -> int:
    h = 14695981039346656037
    for c in b:
        h = ((h ^ c) * 1099511628211) & 0xFFFFFFFFFFFFFFFF
    return h


@njit(cache=True)
def _object_index(a, ks, ke, names, off, first, count, table, size, guess):
    """The header index of object id ``buf[ks:ke]`` (``guess`` first: frames list objects in
    order; then the hash table of ``size`` slots at ``table``), or -1."""
    if 0 <= guess < count and _same_name(a, ks, ke, names, off, first + guess):
        return guess
    mask = np.uint64(size - 1)
    slot = _fnv(a, ks, ke) & mask
    while True:
        j = _i64(table, np.int64(slot))
        if j < 0:
            return -1
        if _same_name(a, ks, ke, names, off, first + j):
            return j
        slot = (slot + _ONE) & mask


@njit(cache=True)
def _key(a, i, end):
    """A key without escapes at byte ``i`` (a quote), then the colon: (ok, start, end, i after the colon)."""
    if i >= end or _u8(a, i) != 34:
        return False, 0, 0, i
    i += 1
    ks = i
    while i < end:
        c = _u8(a, i)
        if c == 34:
            break
        if c == 92 or c < 32:                    # an escape or a control character: not here
            return False, 0, 0, i
        i += 1
    if i >= end:
        return False, 0, 0, i
    ke = i
    i = _ws(a, i + 1, end)
    if i >= end or _u8(a, i) != 58:               # :
        return False, 0, 0, i
    return True, ks, ke, _ws(a, i + 1, end)


@njit(cache=True)
def _string(a, i, end):
    """A JSON string at byte ``i`` checked strictly (escapes, UTF-8): (ok, i after it)."""
    if i >= end or _u8(a, i) != 34:
        return False, i
    i += 1
    while i < end:
        c = _u8(a, i)
        if c == 34:
            return True, i + 1
        if c == 92:
            if i + 1 >= end:
                return False, i
            e = _u8(a, i + 1)
            if e == 117:                          # \uXXXX
                if i + 6 > end:
                    return False, i
                for k in range(i + 2, i + 6):
                    x = _u8(a, k)
                    if not (48 <= x <= 57 or 65 <= x <= 70 or 97 <= x <= 102):
                        return False, i
                i += 6
                continue
            if e != 34 and e != 92 and e != 47 and e != 98 and e != 102 and e != 110 and e != 114 and e != 116:
                return False, i
            i += 2
            continue
        if c < 32:
            return False, i
        if c < 128:
            i += 1
            continue
        # UTF-8: well formed, shortest form, no surrogates, at most U+10FFFF
        if 0xC2 <= c <= 0xDF:
            n, lo, hi = 1, 0x80, 0xBF
        elif c == 0xE0:
            n, lo, hi = 2, 0xA0, 0xBF
        elif c == 0xED:
            n, lo, hi = 2, 0x80, 0x9F
        elif 0xE1 <= c <= 0xEF:
            n, lo, hi = 2, 0x80, 0xBF
        elif c == 0xF0:
            n, lo, hi = 3, 0x90, 0xBF
        elif 0xF1 <= c <= 0xF3:
            n, lo, hi = 3, 0x80, 0xBF
        elif c == 0xF4:
            n, lo, hi = 3, 0x80, 0x8F
        else:
            return False, i
        if i + n >= end:
            return False, i
        x = _u8(a, i + 1)
        if x < lo or x > hi:
            return False, i
        for k in range(i + 2, i + 1 + n):
            x = _u8(a, k)
            if x < 0x80 or x > 0xBF:
                return False, i
        i += 1 + n
    return False, i


@njit(cache=True)
def _null(a, i, end):
    """``null`` at byte ``i``: (ok, i after it)."""
    if (i + 4 <= end and _u8(a, i) == 110 and _u8(a, i + 1) == 117 and _u8(a, i + 2) == 108
            and _u8(a, i + 3) == 108):
        return True, i + 4
    return False, i


@njit(cache=True)
def _literal(a, i, end):
    """``true``, ``false`` or ``null`` at byte ``i``: (ok, i after it)."""
    c = _u8(a, i)
    if c == 110:
        return _null(a, i, end)
    if c == 116:
        if i + 4 <= end and _u8(a, i + 1) == 114 and _u8(a, i + 2) == 117 and _u8(a, i + 3) == 101:
            return True, i + 4
    elif c == 102:
        if (i + 5 <= end and _u8(a, i + 1) == 97 and _u8(a, i + 2) == 108 and _u8(a, i + 3) == 115
                and _u8(a, i + 4) == 101):
            return True, i + 5
    return False, i


@njit(cache=True, inline="always")
def _any_key(a, i, end):
    """An object's key (any JSON string, escapes too) and its colon at byte ``i``: (ok, i after the colon)."""
    ok, i = _string(a, i, end)
    if not ok:
        return False, i
    i = _ws(a, i, end)
    if i >= end or _u8(a, i) != 58:              # :
        return False, i
    return True, i + 1


@njit(cache=True)
def _skip_value(a, i, end):
    """One JSON value at byte ``i``, checked but not read: (ok, i after it). At most 64 deep."""
    depth = 0
    objects = _ZERO                 # bit k: the container at depth k is an object
    want_value = True
    while True:
        if want_value:
            i = _ws(a, i, end)
            if i >= end:
                return False, i
            c = _u8(a, i)
            if c == 123 or c == 91:                        # { [
                j = _ws(a, i + 1, end)
                if j < end and _u8(a, j) == (125 if c == 123 else 93):
                    i = j + 1                              # {} []: a whole value
                else:
                    if depth >= 64:
                        return False, i
                    bit = _ONE << np.uint64(depth)
                    depth += 1
                    i = j
                    if c == 123:
                        objects |= bit
                        ok, i = _any_key(a, i, end)
                        if not ok:
                            return False, i
                    else:
                        objects &= ~bit
                    continue
            elif c == 34:
                ok, i = _string(a, i, end)
                if not ok:
                    return False, i
            elif c == 45 or 48 <= c <= 57:
                st, _, i = _number(a, i, end)
                if st == 1:
                    return False, i
            else:
                ok, i = _literal(a, i, end)
                if not ok:
                    return False, i
        # after a value: the end of it all, or a comma, or the close of its container
        if depth == 0:
            return True, i
        i = _ws(a, i, end)
        if i >= end:
            return False, i
        c = _u8(a, i)
        in_object = (objects >> np.uint64(depth - 1)) & _ONE == _ONE
        if c == 44:                                        # ,
            i = _ws(a, i + 1, end)
            if in_object:
                ok, i = _any_key(a, i, end)
                if not ok:
                    return False, i
            want_value = True
        elif (c == 125 and in_object) or (c == 93 and not in_object):
            depth -= 1
            i += 1
            want_value = False
        else:
            return False, i


@njit(cache=True)
def _vector(a, i, end, n):
    """An array of exactly ``n`` (3 or 4) numbers at byte ``i``: (ok, i after it, x, y, z, w)."""
    v0 = v1 = v2 = v3 = 0.0
    if i >= end or _u8(a, i) != 91:
        return False, i, v0, v1, v2, v3
    i = _ws(a, i + 1, end)
    for k in range(n):
        if k:
            if i >= end or _u8(a, i) != 44:
                return False, i, v0, v1, v2, v3
            i = _ws(a, i + 1, end)
        st, v, i = _number(a, i, end)
        if st != 0:
            return False, i, v0, v1, v2, v3
        if k == 0:
            v0 = v
        elif k == 1:
            v1 = v
        elif k == 2:
            v2 = v
        else:
            v3 = v
        i = _ws(a, i, end)
    if i >= end or _u8(a, i) != 93:
        return False, i, v0, v1, v2, v3
    return True, i + 1, v0, v1, v2, v3


@njit(cache=True, inline="always")
def _member(a, i, end, names, off, first, count, seen):
    """The key of an object's member at byte ``i``: (its index among names ``first`` to
    ``first + count``, i after the colon); the index is -1 for another key, or one whose bit
    is set in ``seen`` (a key given twice)."""
    ok, ks, ke, i = _key(a, i, end)
    if not ok:
        return -1, i
    k = _lookup(a, ks, ke, names, off, first, count)
    if k < 0 or seen & (1 << k):
        return -1, i
    return k, i


@njit(cache=True, inline="always")
def _after_member(a, i, end):
    """What follows a member of an object, at byte ``i``: ``(1, the next key)`` after a comma,
    ``(0, i after the object)`` at its close, ``(-1, i)`` for anything else."""
    i = _ws(a, i, end)
    if i < end:
        c = _u8(a, i)
        if c == 44:                                  # ,
            return 1, _ws(a, i + 1, end)
        if c == 125:                                 # }
            return 0, i + 1
    return -1, i


@njit(cache=True)
def _pose(a, i, end, names, off, want_grip):
    """A hand (``want_grip``) or object pose at byte ``i``: pos, quat (and grip), each once.

    Returns ``(ok, i after it, (px, py, pz), (qx, qy, qz, qw), grip)``.
    """
    px = py = pz = qx = qy = qz = qw = g = 0.0
    bad = (False, i, (px, py, pz), (qx, qy, qz, qw), g)
    if i >= end or _u8(a, i) != 123:
        return bad
    i = _ws(a, i + 1, end)
    seen = 0
    need = 7 if want_grip else 3
    while True:
        k, i = _member(a, i, end, names, off, _POSE_AT, 3 if want_grip else 2, seen)   # pos, quat(, grip)
        if k < 0:
            return bad                               # unknown or repeated
        seen |= 1 << k
        if k == 0:
            ok, i, px, py, pz, _ = _vector(a, i, end, 3)
        elif k == 1:
            ok, i, qx, qy, qz, qw = _vector(a, i, end, 4)
        else:
            st, g, i = _number(a, i, end)
            ok = st == 0
        if not ok:
            return bad
        more, i = _after_member(a, i, end)
        if more == 1:
            continue
        if more == 0 and seen == need:
            return True, i, (px, py, pz), (qx, qy, qz, qw), g
        return bad


@njit(cache=True)
def _same_text(a, s, e, i, end):
    """Whether the bytes from ``i`` are those of ``buf[s:e]``."""
    n = e - s
    if i + n > end:
        return False
    for k in range(n):
        if _u8(a, i + k) != _u8(a, s + k):
            return False
    return True


@njit(cache=True, inline="always")
def _frame(a, i, end, row, first, names, off, H, O, table, size,
           t, hpos, hquat, grip, opos, oquat, given, span, seen_at):
    """One frame object at byte ``i`` into row ``row`` of the arrays: (ok, i after it).

    A value whose text is that of the same field in the row before, or of
    the same object's pose where it was last given (rows from ``first``;
    ``seen_at[o]``: that row, and where its text is), is not read again:
    the same text is the same value, and a JSON value ends where its text
    does. (Poses: a file that writes every object in every frame repeats
    the still ones' text; measured on the benchmark's dense hour, the kernel
    reads it 1.8x as fast so, and the sparse hour, whose poses all differ,
    no slower.)
    """
    for o in range(O):
        given[row, o] = False
    for f in range(5):
        span[row, f, 0] = _NONE
        span[row, f, 1] = _NONE
    if i >= end or _u8(a, i) != 123:
        return False, i
    i = _ws(a, i + 1, end)
    seen = 0
    while True:
        k, i = _member(a, i, end, names, off, _FRAME_AT, 8, seen)
        if k < 0:
            return False, i                          # unknown or repeated
        seen |= 1 << k
        if k == _K_T:
            st, v, i = _number(a, i, end)
            if st != 0:
                return False, i
            t[row] = v
        elif k == _K_HANDS:
            if i >= end or _u8(a, i) != 123:
                return False, i
            i = _ws(a, i + 1, end)
            hseen = 0
            more = 1
            while more == 1:
                h, i = _member(a, i, end, names, off, _HANDS_AT, H, hseen)
                if h < 0:
                    return False, i
                hseen |= 1 << h
                ok, i, p, q, g = _pose(a, i, end, names, off, True)
                if not ok:
                    return False, i
                hpos[row, h, 0], hpos[row, h, 1], hpos[row, h, 2] = p
                hquat[row, h, 0], hquat[row, h, 1], hquat[row, h, 2], hquat[row, h, 3] = q
                grip[row, h] = g
                more, i = _after_member(a, i, end)
            if more < 0 or hseen != (1 << H) - 1:
                return False, i                      # not an object, or a hand of the header missing
        elif k == _K_OBJECTS:
            if i < end and _u8(a, i) == 110:         # null: as if left out
                ok, i = _null(a, i, end)
                if not ok:
                    return False, i
            else:
                if i >= end or _u8(a, i) != 123:
                    return False, i
                i = _ws(a, i + 1, end)
                if i < end and _u8(a, i) == 125:
                    i += 1
                else:
                    guess = 0
                    more = 1
                    while more == 1:
                        ok, ks, ke, i = _key(a, i, end)
                        if not ok:
                            return False, i
                        o = _object_index(a, ks, ke, names, off, _HANDS_AT + H, O, table, size, guess)
                        if o < 0 or given[row, o]:
                            return False, i
                        given[row, o] = True
                        guess = o + 1
                        r0, s0, e0 = seen_at[o, 0], seen_at[o, 1], seen_at[o, 2]
                        at = i
                        if first <= r0 < row and _same_text(a, s0, e0, i, end):
                            for c in range(3):
                                opos[row, o, c] = opos[r0, o, c]
                            for c in range(4):
                                oquat[row, o, c] = oquat[r0, o, c]
                            i += e0 - s0
                        else:
                            ok, i, p, q, _ = _pose(a, i, end, names, off, False)
                            if not ok:
                                return False, i
                            opos[row, o, 0], opos[row, o, 1], opos[row, o, 2] = p
                            oquat[row, o, 0], oquat[row, o, 1], oquat[row, o, 2], oquat[row, o, 3] = q
                        seen_at[o, 0], seen_at[o, 1], seen_at[o, 2] = row, at, i
                        more, i = _after_member(a, i, end)
                    if more < 0:
                        return False, i
        else:
            f = k - 3
            if i < end and _u8(a, i) == 110:         # null: as if left out
                ok, i = _null(a, i, end)
                if not ok:
                    return False, i
            else:
                if i >= end or _u8(a, i) != _OPEN[f]:
                    return False, i
                s = i
                s0, e0 = span[row - 1, f, 0], span[row - 1, f, 1]
                if row > first and s0 >= 0 and _same_text(a, s0, e0, i, end):
                    i += e0 - s0
                else:
                    ok, i = _skip_value(a, i, end)
                    if not ok:
                        return False, i
                span[row, f, 0] = s
                span[row, f, 1] = i
                if f == _EVENTS and _u8(a, _ws(a, s + 1, end)) == 93:
                    span[row, f, 0] = _EMPTY
                    span[row, f, 1] = _EMPTY
        more, i = _after_member(a, i, end)
        if more == 1:
            continue
        if more == 0 and seen & 3 == 3:              # not without t and hands
            return True, i
        return False, i


@njit(cache=True)
def _same_span(a, s0, e0, s1, e1):
    """Whether two located values are given alike (both left out, or the same text)."""
    if s0 < 0 or s1 < 0:
        return s0 == s1
    if e0 - s0 != e1 - s1:
        return False
    for k in range(e0 - s0):
        if _u8(a, s0 + k) != _u8(a, s1 + k):
            return False
    return True


@njit(cache=True)
def scan_frames(buf, pos, end, line, row, cap, names, off, H, table,
                t, hpos, hquat, grip, opos, oquat, given, lines, lstart, lend, span, change):
    """Read the frame lines of ``buf[pos:end]`` into rows ``row`` onwards, up to row ``cap``.

    ``line`` is the number of the line before ``pos``; ``names``/``off``
    the name table (frame keys, pose keys, the header's hands, its
    objects), ``table`` the objects' hash table. Blank lines are passed
    over. Returns ``(status, pos, line, row)``: :data:`END` (every line
    read), :data:`FULL` (row ``cap`` reached; ``pos`` is the next line) or
    :data:`STOPPED` (``pos`` is the start of a line this kernel does not
    read, ``line`` the one before it). A row gets ``change[r, f]`` where
    field f is given otherwise than in the row before (always in the first).
    """
    a = buf.ctypes.data
    na, oa, ta = names.ctypes.data, off.ctypes.data, table.ctypes.data
    size = table.shape[0]
    O = opos.shape[1]
    first = row
    seen_at = np.full((O, 3), -1, np.int64)       # per object: the row it was last read in, its text
    while pos < end:
        if row >= cap:
            return FULL, pos, line, row
        j = pos
        while j < end and _u8(a, j) != 10:
            j += 1
        i = _ws(a, pos, j)
        if i >= j:                                   # a blank line
            line += 1
            pos = j + 1
            continue
        ok, i = _frame(a, i, j, row, first, na, oa, H, O, ta, size, t, hpos, hquat, grip, opos, oquat, given, span,
                       seen_at)
        if not ok or _ws(a, i, j) != j:
            return STOPPED, pos, line, row
        line += 1
        lines[row] = line
        lstart[row] = pos
        lend[row] = j
        for f in range(5):
            change[row, f] = row == first or not _same_span(a, span[row - 1, f, 0], span[row - 1, f, 1],
                                                            span[row, f, 0], span[row, f, 1])
        row += 1
        pos = j + 1
    return END, min(pos, end), line, row


# ---------------------------------------------------------------------------- the Python side

_FAILED = (msgspec.DecodeError, msgspec.ValidationError, BadField)


class FrameScanner:
    """Reads frame lines from a file's bytes into :class:`~.chunks.Columns` (see the module's words).

    Parameters
    ----------
    header : Header
    names : HeaderNames
        Of ``header``.
    decoder : FrameDecoder
        The block path's decoder, whose conversions of held and truth this
        one shares.
    """

    def __init__(self, header: Header, names: HeaderNames, decoder):
        self.names = names
        ids = [o.encode() for o in names.obj_ids]
        self.H = len(names.hands)
        self.name_data, self.name_off = _names_table([*_FRAME_KEYS, *_POSE_KEYS,
                                                      *(h.encode() for h in names.hands), *ids])
        size = 8
        while size < 2 * len(ids):
            size *= 2
        self.obj_table = np.full(size, -1, np.int64)
        for j, b in enumerate(ids):
            slot = _fnv_py(b) & (size - 1)
            while self.obj_table[slot] >= 0:
                slot = (slot + 1) & (size - 1)
            self.obj_table[slot] = j
        dec = field_decoders(names)
        held, pairs, truth, self._events = (dec["held"].decode, dec["contacts"].decode, dec["truth"].decode,
                                            dec["events"].decode)
        self._convert = {
            _HELD: lambda raw: decoder._held_of(held(raw)),
            _CONTACTS: lambda raw: names.contacts(pairs(raw)),
            _CONNECTABLE: lambda raw: names.connectable(pairs(raw)),
            _TRUTH: lambda raw: decoder._truth_of(truth(raw)),
        }
        self._caches = {f: {} for f in self._convert}

    def scan(self, cols, buf: bytes, arr: np.ndarray, pos: int, end: int, line: int) -> tuple[int, int, int]:
        """Read the frame lines of ``buf[pos:end]`` (``arr``: its bytes as uint8) into ``cols``.

        ``line`` is the number of the line before ``pos``. Returns
        ``(status, pos, line)`` as :func:`scan_frames` does: at :data:`STOPPED`,
        ``pos`` is the line the other paths must read.
        """
        first = cols.n
        status, pos, line, n = scan_frames(
            arr, pos, end, line, first, cols.cap, self.name_data, self.name_off, self.H, self.obj_table,
            cols.t, cols.hpos, cols.hquat, cols.grip, cols.opos, cols.oquat, cols.given,
            cols.line, cols.lstart, cols.lend, cols.span, cols.change)
        if n > first:
            good = self._values(cols, buf, first, n)
            if good < n:                 # a value these decoders refuse: the other paths say why
                status, pos, line, n = STOPPED, int(cols.lstart[good]), int(cols.line[good]) - 1, good
            cols.scanned(first, n, buf)
        return status, pos, line

    def _values(self, cols, buf: bytes, first: int, n: int) -> int:
        """Convert the located fields of rows ``first`` to ``n`` into ``cols``' lists; the rows that
        converted end at the returned row (``n``: all)."""
        span, change = cols.span, cols.change
        out = {}
        for f, convert in self._convert.items():
            cache = self._caches[f]
            starts = (np.flatnonzero(change[first:n, f]) + first).tolist()
            bounds = starts[1:] + [n]
            values = []
            for r, s, e, stop in zip(starts, span[starts, f, 0].tolist(), span[starts, f, 1].tolist(), bounds):
                if s < 0:
                    v = None
                else:
                    try:
                        v = cached(cache, buf[s:e], convert)
                    except _FAILED:
                        n = r
                        break
                values += [v] * (stop - r)
            out[f] = values
        empty: list = []                 # frames without events share one empty list (none is changed)
        events = [empty] * (n - first)
        for r in (np.flatnonzero(span[first:n, _EVENTS, 0] >= 0) + first).tolist():
            try:
                events[r - first] = self.names.events(self._events(buf[span[r, _EVENTS, 0]:span[r, _EVENTS, 1]]))
            except _FAILED:
                n = r
                break
        m = n - first
        cols.held += out[_HELD][:m]
        cols.contacts += out[_CONTACTS][:m]
        cols.connectable += out[_CONNECTABLE][:m]
        cols.events += events[:m]
        cols.truth += out[_TRUTH][:m]
        return n
