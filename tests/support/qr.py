"""The modules of a QR code drawn by segno's `svg_inline`, read back from its SVG path."""

from __future__ import annotations

import re


def svg_modules(svg: str) -> list[list[bool]]:
    """The dark modules of a segno inline SVG (one path of horizontal runs: `M x y` to a
    row's start at y + 0.5, `h n` a run of n dark modules, `m dx dy` a move), as rows,
    without the quiet zone (as segno's `matrix`)."""
    size = int(re.search(r'viewBox="0 0 (\d+) (\d+)"', svg).group(1))
    d = re.search(r'<path stroke="#000" d="([^"]+)"', svg).group(1)
    grid = [[False] * size for _ in range(size)]
    x = y = 0.0
    for op, args in re.findall(r"([MmHh])([-\d. ]+)", d):
        nums = [float(v) for v in args.split()]
        if op == "M":
            x, y = nums
        elif op == "m":
            x, y = x + nums[0], y + nums[1]
        else:
            n = nums[0] if op == "h" else nums[0] - x
            for i in range(int(round(n))):
                grid[int(y - 0.5)][int(x) + i] = True
            x += n
    border = next(i for i, row in enumerate(grid) if any(row))
    return [row[border : size - border] for row in grid[border : size - border]]
