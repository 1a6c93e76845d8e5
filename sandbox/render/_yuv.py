"""RGBA → planar I420 (BT.709, limited range) for H.264, a whole frame or only rectangles of it."""

from __future__ import annotations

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


def convert_rect(rgba: np.ndarray, planes: np.ndarray, rect: tuple[int, int, int, int]) -> None:
    """Convert the RGBA pixels (H×W×4) of ``rect`` (rows r0:r1, columns c0:c1, widened to even
    bounds and clipped to the frame) into the flat I420 buffer ``planes`` (Y, then U, then V)."""
    height, width = rgba.shape[:2]
    r0, r1, c0, c1 = rect
    r0, c0 = max(0, r0 - r0 % 2), max(0, c0 - c0 % 2)
    r1, c1 = min(height, r1 + r1 % 2), min(width, c1 + c1 % 2)
    if r1 <= r0 or c1 <= c0:
        return
    n = width * height
    y = planes[:n].reshape(height, width)
    u = planes[n:n + n // 4].reshape(height // 2, width // 2)
    v = planes[n + n // 4:].reshape(height // 2, width // 2)
    y[r0:r1, c0:c1], u[r0 // 2:r1 // 2, c0 // 2:c1 // 2], v[r0 // 2:r1 // 2, c0 // 2:c1 // 2] = \
        rgba_to_i420(rgba[r0:r1, c0:c1])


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
