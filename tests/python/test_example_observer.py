"""examples/python/observer.py draws Figure 3 from impactkit.observe: the PNG exists, is a valid
PNG of the expected size and is not blank."""

import os
import struct
import subprocess
import sys
import zlib

import numpy as np


def read_png(path):
    """(width, height) from the PNG's own header (signature, IHDR, every chunk's CRC checked
    here), and the pixels decoded by matplotlib's reader (Pillow), a second decoder."""
    data = open(path, "rb").read()
    assert data[:8] == b"\x89PNG\r\n\x1a\n", "not a PNG signature"
    pos, header, kinds = 8, None, []
    while pos < len(data):
        length, kind = struct.unpack(">I4s", data[pos:pos + 8])
        body = data[pos + 8:pos + 8 + length]
        crc = struct.unpack(">I", data[pos + 8 + length:pos + 12 + length])[0]
        assert zlib.crc32(kind + body) == crc, f"bad CRC in chunk {kind}"
        if kind == b"IHDR":
            header = struct.unpack(">II", body[:8])
        kinds.append(kind)
        pos += 12 + length
    assert kinds[0] == b"IHDR" and kinds[-1] == b"IEND" and b"IDAT" in kinds
    import matplotlib.image

    pixels = np.asarray(matplotlib.image.imread(path))
    assert pixels.shape[:2] == (header[1], header[0])
    return header[0], header[1], np.round(pixels * 255).astype(int)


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
