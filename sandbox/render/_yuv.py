"""RGBA → planar I420 (BT.709, limited range) for H.264, a whole frame or only rectangles of it.

:func:`rgba_to_i420` converts an array; :func:`convert_rects` converts several rectangles of a
frame into an I420 buffer in one vectorised pass (the same arithmetic, so the same bytes): a frame
of a video changes in a dozen small rectangles, and one pass over all of them costs a fraction of
a dozen conversions, each paying numpy's per-call overhead ~25 times."""

from __future__ import annotations

import sys

import numpy as np

# BT.709, limited ("TV") range, in 14-bit fixed point: what H.264 players assume for HD video.
_S = 14
_KR, _KB = 0.2126, 0.0722
_KG = 1.0 - _KR - _KB
_CY = [round(k * 219 / 255 * (1 << _S)) for k in (_KR, _KG, _KB)]
_CU = [round(k * 224 / 255 * (1 << _S)) for k in (-_KR / (2 * (1 - _KB)), -_KG / (2 * (1 - _KB)), 0.5)]
_CV = [round(k * 224 / 255 * (1 << _S)) for k in (0.5, -_KG / (2 * (1 - _KR)), -_KB / (2 * (1 - _KR)))]


def rgba_to_i420(rgba: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """RGBA (H×W×4 uint8, H and W even) → Y (H×W), U and V (H/2×W/2): BT.709 limited range,
    chroma the mean of each 2×2 block. Alpha is ignored."""
    r = rgba[..., 0].astype(np.int32)
    g = rgba[..., 1].astype(np.int32)
    b = rgba[..., 2].astype(np.int32)
    y = (_CY[0] * r + _CY[1] * g + _CY[2] * b + ((16 << _S) + (1 << (_S - 1)))) >> _S
    rs = r[0::2, 0::2] + r[1::2, 0::2] + r[0::2, 1::2] + r[1::2, 1::2]
    gs = g[0::2, 0::2] + g[1::2, 0::2] + g[0::2, 1::2] + g[1::2, 1::2]
    bs = b[0::2, 0::2] + b[1::2, 0::2] + b[0::2, 1::2] + b[1::2, 1::2]
    offset = (128 << (_S + 2)) + (1 << (_S + 1))
    u = (_CU[0] * rs + _CU[1] * gs + _CU[2] * bs + offset) >> (_S + 2)
    v = (_CV[0] * rs + _CV[1] * gs + _CV[2] * bs + offset) >> (_S + 2)
    return y.astype(np.uint8), u.astype(np.uint8), v.astype(np.uint8)


def merge_rects(rects: list[tuple[int, int, int, int]]) -> list[tuple[int, int, int, int]]:
    """Merge overlapping (r0, r1, c0, c1) rectangles (fewer, larger conversions)."""
    rects = [r for r in rects if r[1] > r[0] and r[3] > r[2]]
    merged = True
    while merged and len(rects) > 1:
        merged = False
        for i in range(len(rects)):
            for j in range(i + 1, len(rects)):
                a, b = rects[i], rects[j]
                if a[0] <= b[1] and b[0] <= a[1] and a[2] <= b[3] and b[2] <= a[3]:
                    rects[i] = (min(a[0], b[0]), max(a[1], b[1]), min(a[2], b[2]), max(a[3], b[3]))
                    del rects[j]
                    merged = True
                    break
            if merged:
                break
    return rects


def _even_blocks(rect: tuple[int, int, int, int], height: int, width: int) -> tuple[np.ndarray, np.ndarray] | None:
    """The 2×2 blocks that cover ``rect`` (rows r0:r1, columns c0:c1, widened to even bounds and
    clipped to the frame): their flat indices over the H/2×W/2 chroma grid and the flat pixel
    indices of their top-left pixels; None if there are none."""
    r0, r1, c0, c1 = rect
    b0, b1 = max(0, r0) // 2, (min(height, r1) + 1) // 2
    k0, k1 = max(0, c0) // 2, (min(width, c1) + 1) // 2
    if b1 <= b0 or k1 <= k0:
        return None
    rows, cols = np.arange(b0, b1)[:, None], np.arange(k0, k1)
    return (rows * (width // 2) + cols).ravel(), (rows * (2 * width) + 2 * cols).ravel()


_Y_OFFSET = (16 << _S) + (1 << (_S - 1))  # the luma offset and rounding, in fixed point
_C_OFFSET = (128 << (_S + 2)) + (1 << (_S + 1))  # the chroma offset and rounding, for sums of four pixels
_RGB_SHIFTS = (0, 8, 16) if sys.byteorder == "little" else (24, 16, 8)  # R, G, B in a pixel's 32-bit word


def convert_rects(rgba: np.ndarray, planes: np.ndarray, rects: list[tuple[int, int, int, int]]) -> None:
    """Convert the RGBA pixels (H×W×4, C-contiguous) of every rectangle in ``rects`` (rows r0:r1,
    columns c0:c1, widened to even bounds and clipped to the frame) into the flat I420 buffer
    ``planes`` (Y, then U, then V), in one pass: exactly the
    bytes that converting each rectangle, or the whole frame, with :func:`rgba_to_i420` gives.
    Overlapping rectangles are converted twice, to the same values."""
    height, width = rgba.shape[:2]
    pieces = [p for p in (_even_blocks(r, height, width) for r in rects) if p is not None]
    if not pieces:
        return
    blocks = np.concatenate([p[0] for p in pieces])
    corner = np.concatenate([p[1] for p in pieces])  # pixel index of each block's top-left pixel
    pixels = np.concatenate([corner, corner + 1, corner + width, corner + width + 1])
    packed = rgba.reshape(-1).view(np.int32).take(pixels)  # one 32-bit word per pixel: R in the low byte
    r, g, b = ((packed >> shift) & 255 for shift in _RGB_SHIFTS)
    y = r * _CY[0]
    y += g * _CY[1]
    y += b * _CY[2]
    y += _Y_OFFSET
    y >>= _S
    planes.put(pixels, y)  # the luma plane is H×W: a pixel's index is its luma's
    count = len(blocks)
    rs, gs, bs = (c.reshape(4, count).sum(axis=0) for c in (r, g, b))
    n = width * height
    for base, k in ((n, _CU), (n + n // 4, _CV)):
        c = rs * k[0]
        c += gs * k[1]
        c += bs * k[2]
        c += _C_OFFSET
        c >>= _S + 2
        planes.put(base + blocks, c)
