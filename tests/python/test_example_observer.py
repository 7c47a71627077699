"""examples/python/observer.py draws Figure 3 from impactkit.observe: the PNG exists, is a valid
PNG of the expected size and is not blank."""

import os
import struct
import subprocess
import sys
import zlib

import numpy as np


def read_png(path):
    """(width, height, pixels as an array) of an 8-bit RGB(A) non-interlaced PNG (matplotlib's
    Agg output), decoded with zlib alone (an independent reader)."""
    data = open(path, "rb").read()
    assert data[:8] == b"\x89PNG\r\n\x1a\n", "not a PNG signature"
    pos, idat, header = 8, b"", None
    while pos < len(data):
        length, kind = struct.unpack(">I4s", data[pos:pos + 8])
        body = data[pos + 8:pos + 8 + length]
        crc = struct.unpack(">I", data[pos + 8 + length:pos + 12 + length])[0]
        assert zlib.crc32(kind + body) == crc, f"bad CRC in chunk {kind}"
        if kind == b"IHDR":
            header = struct.unpack(">IIBBBBB", body)
        elif kind == b"IDAT":
            idat += body
        pos += 12 + length
    width, height, depth, color, _, _, interlace = header
    assert depth == 8 and color in (2, 6) and interlace == 0
    channels = 3 if color == 2 else 4
    raw = zlib.decompress(idat)
    stride = width * channels
    out = np.zeros((height, stride), dtype=np.int32)
    prev = np.zeros(stride, dtype=np.int32)
    for y in range(height):
        f = raw[y * (stride + 1)]
        line = np.frombuffer(raw, np.uint8, stride, y * (stride + 1) + 1).astype(np.int32)
        if f == 0:
            cur = line
        elif f == 2:
            cur = (line + prev) & 0xFF
        else:  # Sub, Average, Paeth: byte by byte
            cur = np.zeros(stride, dtype=np.int32)
            for x in range(stride):
                a = cur[x - channels] if x >= channels else 0
                b, c = prev[x], prev[x - channels] if x >= channels else 0
                if f == 1:
                    p = a
                elif f == 3:
                    p = (a + b) // 2
                else:
                    pa, pb, pc = abs(b - c), abs(a - c), abs(a + b - 2 * c)
                    p = a if pa <= pb and pa <= pc else (b if pb <= pc else c)
                cur[x] = (line[x] + p) & 0xFF
        out[y] = cur
        prev = cur
    return width, height, out.reshape(height, width, channels)


def test_observer_example_draws_figure_3(source_dir, tmp_path):
    png = tmp_path / "figure3.png"
    r = subprocess.run([sys.executable, str(source_dir / "examples" / "python" / "observer.py"),
                        "--t-end", "60", "--out", str(png)], capture_output=True, text=True,
                       env=dict(os.environ, MPLBACKEND="Agg"))
    assert r.returncode == 0, r.stderr
    assert "wrote" in r.stdout
    width, height, pixels = read_png(png)
    assert (width, height) == (1000, 800)  # figsize (10, 8) at 100 dpi
    rgb = pixels[:, :, :3]
    # Not blank: a white background with dark curves, and the master's blue and the slave's red.
    assert (rgb.min(axis=2) > 240).mean() > 0.5
    assert (rgb.max(axis=2) < 60).sum() > 1000
    blue = (rgb[:, :, 2] > 120) & (rgb[:, :, 0] < 80)
    red = (rgb[:, :, 0] > 150) & (rgb[:, :, 2] < 80)
    assert blue.sum() > 500 and red.sum() > 200
