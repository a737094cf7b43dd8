"""The joint-encoder board's side of its serial port: orca-core's ``AA A9`` auto-stream frames.

Frame: ``AA A9`` header, reserved 0x00, effective length (u16 LE) = 1 + 34, an error byte, 17
little-endian u16 words (angle bits 0-13, angle-error bit 14, even-parity bit 15 over the whole
word), then the LRC (two's complement of the byte sum).  The board streams continuously at about
466 Hz (orca-core's ``ENCODER_FRAME_PERIOD_S`` comment); nothing is ever written to it.
"""

from __future__ import annotations

import numpy as np

NUM_SLOTS = 17
FRAME_HZ = 466.0
PARITY_BIT = 1 << 15
ANGLE_ERROR_BIT = 1 << 14
ANGLE_MASK = 0x3FFF


def lrc(data: bytes) -> int:
    return (0x100 - (sum(data) & 0xFF)) & 0xFF


def with_parity(words: np.ndarray) -> np.ndarray:
    """Set bit 15 so that every word has an even number of ones (what the chip sends)."""
    w = np.asarray(words, dtype=np.uint16) & 0x7FFF
    ones = np.array([bin(int(x)).count("1") for x in w])
    return (w | np.where(ones % 2 == 1, PARITY_BIT, 0)).astype(np.uint16)


def encoder_frame(counts: np.ndarray, parity_bad: set[int] = frozenset(), angle_error: set[int] = frozenset()) -> bytes:
    """One frame from 14-bit counts; slots in ``parity_bad`` get a wrong parity bit, slots in
    ``angle_error`` the chip's angle-error flag."""
    words = np.asarray(counts, dtype=np.int64) & ANGLE_MASK
    for slot in angle_error:
        words[slot] |= ANGLE_ERROR_BIT
    words = with_parity(words)
    for slot in parity_bad:
        words[slot] ^= PARITY_BIT
    payload = bytes([0]) + words.astype("<u2").tobytes()
    body = b"\xaa\xa9\x00" + len(payload).to_bytes(2, "little") + payload
    return body + bytes([lrc(body)])
