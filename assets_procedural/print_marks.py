"""Marks printed on packaging: EAN-13 barcodes, QR-like code blocks, logos and made-up words.

Pure functions of a ``numpy.random.Generator`` (and PIL drawing handles), so a label is
reproducible from its seed. The barcode follows the EAN-13 symbology exactly (module widths,
guard bars, parity pattern and check digit); the code block has a QR code's finder and timing
patterns around random data modules (it does not decode).
"""

from __future__ import annotations

import numpy as np
from PIL import ImageDraw

#: EAN-13 left-hand "L" (odd parity) codes of the digits 0-9, 7 modules each, 1 = bar.
_EAN_L = ("0001101", "0011001", "0010011", "0111101", "0100011", "0110001", "0101111", "0111011", "0110111", "0001011")
#: Parity of the six left digits (L or G) chosen by the first digit.
_EAN_PARITY = ("LLLLLL", "LLGLGG", "LLGGLG", "LLGGGL", "LGLLGG", "LGGLLG", "LGGGLL", "LGLGLG", "LGLGGL", "LGGLGL")


def ean13_check_digit(digits12: str) -> int:
    """Check digit of 12 EAN digits (weights 1, 3 alternating from the left)."""
    if len(digits12) != 12 or not digits12.isdigit():
        raise ValueError(f"EAN-13 needs 12 digits before the check digit; got {digits12!r}")
    total = sum(int(d) * (3 if i % 2 else 1) for i, d in enumerate(digits12))
    return (10 - total % 10) % 10


def ean13_modules(digits13: str) -> np.ndarray:
    """(95,) bool: the bar pattern of a 13-digit EAN code (True = bar), guards included.

    Raises ValueError when the string is not 13 digits or its check digit is wrong.
    """
    if len(digits13) != 13 or not digits13.isdigit():
        raise ValueError(f"EAN-13 code must be 13 digits; got {digits13!r}")
    if ean13_check_digit(digits13[:12]) != int(digits13[12]):
        raise ValueError(f"EAN-13 code {digits13} has a wrong check digit (expected {ean13_check_digit(digits13[:12])})")
    bits = "101"
    for digit, parity in zip(digits13[1:7], _EAN_PARITY[int(digits13[0])]):
        code = _EAN_L[int(digit)]
        # G codes are the reversed complement of L codes, i.e. the reversed R codes.
        bits += code if parity == "L" else "".join("1" if c == "0" else "0" for c in code)[::-1]
    bits += "01010"
    for digit in digits13[7:]:
        bits += "".join("1" if c == "0" else "0" for c in _EAN_L[int(digit)])
    bits += "101"
    return np.array([c == "1" for c in bits], dtype=bool)


def random_ean13(rng: np.random.Generator) -> str:
    """A random valid 13-digit EAN code."""
    body = "".join(str(d) for d in rng.integers(0, 10, size=12))
    return body + str(ean13_check_digit(body))


def qr_like_modules(rng: np.random.Generator, *, size: int = 25) -> np.ndarray:
    """(size, size) bool: QR-style finder squares in three corners, timing rows, random data."""
    if size < 21:
        raise ValueError(f"a QR-like block needs at least 21 modules a side; got {size}")
    grid = rng.uniform(size=(size, size)) < 0.5
    for r0, c0 in ((0, 0), (0, size - 7), (size - 7, 0)):
        grid[max(r0 - 1, 0) : r0 + 8, max(c0 - 1, 0) : c0 + 8] = False  # light separator
        grid[r0 : r0 + 7, c0 : c0 + 7] = True
        grid[r0 + 1 : r0 + 6, c0 + 1 : c0 + 6] = False
        grid[r0 + 2 : r0 + 5, c0 + 2 : c0 + 5] = True
    timing = np.arange(8, size - 8) % 2 == 0
    grid[6, 8 : size - 8] = timing
    grid[8 : size - 8, 6] = timing
    return grid


def draw_modules(draw: ImageDraw.ImageDraw, modules: np.ndarray, box: tuple[float, float, float, float], ink) -> None:
    """Fill the True cells of a (rows, cols) bool grid stretched over ``box`` = (x0, y0, x1, y1)."""
    x0, y0, x1, y1 = box
    rows, cols = modules.shape
    cw, ch = (x1 - x0) / cols, (y1 - y0) / rows
    for r, c in zip(*np.nonzero(modules)):
        draw.rectangle([x0 + c * cw, y0 + r * ch, x0 + (c + 1) * cw - 1, y0 + (r + 1) * ch - 1], fill=ink)


def draw_logo(draw: ImageDraw.ImageDraw, rng: np.random.Generator, centre: tuple[float, float], radius: float, colours) -> None:
    """A procedural logo inside a circle of ``radius`` px: star, sunburst, rings, leaf or wave badge.

    ``colours`` is a sequence of at least three RGB tuples (fill, accent, outline).
    """
    cx, cy = centre
    kind = int(rng.integers(0, 5))
    fill, accent, outline = colours[0], colours[1], colours[2]
    width = max(2, int(radius / 12))
    if kind == 0:  # star
        n = int(rng.integers(4, 9))
        angles = np.linspace(0, 2 * np.pi, 2 * n, endpoint=False) + rng.uniform(0, np.pi)
        radii = np.where(np.arange(2 * n) % 2 == 0, radius, radius * rng.uniform(0.35, 0.6))
        draw.polygon([(cx + q * np.cos(a), cy + q * np.sin(a)) for q, a in zip(radii, angles)], fill=fill, outline=outline)
    elif kind == 1:  # sunburst: disc and rays
        n = int(rng.integers(8, 20))
        for a in np.linspace(0, 2 * np.pi, n, endpoint=False) + rng.uniform(0, np.pi):
            draw.line([cx + 0.55 * radius * np.cos(a), cy + 0.55 * radius * np.sin(a), cx + radius * np.cos(a), cy + radius * np.sin(a)], fill=accent, width=width)
        draw.ellipse([cx - 0.45 * radius, cy - 0.45 * radius, cx + 0.45 * radius, cy + 0.45 * radius], fill=fill)
    elif kind == 2:  # concentric rings with an off-centre dot
        for k, q in enumerate(np.linspace(radius, 0.3 * radius, int(rng.integers(2, 5)))):
            draw.ellipse([cx - q, cy - q, cx + q, cy + q], fill=(fill, accent)[k % 2], outline=outline, width=width)
        a = rng.uniform(0, 2 * np.pi)
        draw.ellipse([cx + 0.55 * radius * np.cos(a) - 0.15 * radius, cy + 0.55 * radius * np.sin(a) - 0.15 * radius,
                      cx + 0.55 * radius * np.cos(a) + 0.15 * radius, cy + 0.55 * radius * np.sin(a) + 0.15 * radius], fill=outline)
    elif kind == 3:  # leaf: two arcs and a vein
        tilt = rng.uniform(0, np.pi)
        t = np.linspace(-1.0, 1.0, 24)
        along, across = radius * t, 0.45 * radius * (1 - t * t)
        upper = [(cx + a * np.cos(tilt) - b * np.sin(tilt), cy + a * np.sin(tilt) + b * np.cos(tilt)) for a, b in zip(along, across)]
        lower = [(cx + a * np.cos(tilt) + b * np.sin(tilt), cy + a * np.sin(tilt) - b * np.cos(tilt)) for a, b in zip(along[::-1], across[::-1])]
        draw.polygon(upper + lower, fill=fill, outline=outline)
        draw.line([upper[0], upper[-1]], fill=accent, width=width)
    else:  # wave badge: a rounded square with two waves across
        draw.rounded_rectangle([cx - radius, cy - 0.8 * radius, cx + radius, cy + 0.8 * radius], radius=0.3 * radius, fill=fill, outline=outline, width=width)
        x = np.linspace(cx - 0.9 * radius, cx + 0.9 * radius, 32)
        phase = rng.uniform(0, 2 * np.pi)
        for offset in (-0.25, 0.2):
            y = cy + offset * radius + 0.15 * radius * np.sin(3.0 * (x - cx) / radius + phase)
            draw.line(list(zip(x, y)), fill=accent, width=2 * width)


_SYLLABLES = (
    "ba", "be", "bo", "ca", "co", "da", "di", "do", "fa", "fi", "ga", "go", "ka", "ki", "la", "le", "li", "lo",
    "lu", "ma", "me", "mi", "mo", "na", "ne", "no", "pa", "pe", "po", "ra", "re", "ri", "ro", "sa", "se", "so",
    "ta", "te", "ti", "to", "va", "ve", "vi", "za", "zo", "ar", "el", "in", "or", "us", "an", "en", "ix", "ux",
)


def word(rng: np.random.Generator, *, syllables: tuple[int, int] = (1, 4)) -> str:
    """A made-up lower-case word of ``syllables`` (min, max) syllables."""
    n = int(rng.integers(syllables[0], syllables[1] + 1))
    return "".join(_SYLLABLES[int(i)] for i in rng.integers(0, len(_SYLLABLES), size=n))


def sentence(rng: np.random.Generator, *, words: tuple[int, int] = (3, 9)) -> str:
    """Made-up words with the odd number, unit or percentage, as on an ingredients list."""
    parts = []
    for _ in range(int(rng.integers(words[0], words[1] + 1))):
        roll = rng.uniform()
        if roll < 0.12:
            parts.append(f"{rng.integers(1, 999)}{('g', 'ml', '%', 'mg', 'kJ')[int(rng.integers(0, 5))]}")
        elif roll < 0.2:
            parts.append(f"{rng.uniform(0, 99):.1f}")
        else:
            parts.append(word(rng))
    text = " ".join(parts)
    return text[0].upper() + text[1:] + ("." if rng.uniform() < 0.5 else ",")
