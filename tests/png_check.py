#!/usr/bin/env python3
"""png_check.py PNG RGBA W H [--alpha]: decodes PNG with the standard library alone (zlib's inflate,
the five row filters of the PNG specification, every chunk's CRC) and compares its pixels with the
8-bit image build/dvr makes from the raw float RGBA file RGBA (premultiplied, rows bottom to top):
over black, value = colour clamped to [0, 1]; with --alpha (--background none), straight colour and
alpha. The arithmetic is the CLI's, in float32. Prints the number of differing bytes; exit 0 when
there are none."""
import struct
import sys
import zlib


def f32(x):
    return struct.unpack('<f', struct.pack('<f', x))[0]


def to_byte(v):
    v = 0.0 if v < 0 else 1.0 if v > 1 else v
    return int(f32(f32(v * 255.0) + 0.5))


def decode(path):
    data = open(path, 'rb').read()
    if data[:8] != b'\x89PNG\r\n\x1a\n':
        sys.exit('not a PNG signature')
    pos, idat, ihdr = 8, b'', None
    while pos < len(data):
        n, kind = struct.unpack('>I4s', data[pos:pos + 8])
        body = data[pos + 8:pos + 8 + n]
        crc, = struct.unpack('>I', data[pos + 8 + n:pos + 12 + n])
        if zlib.crc32(kind + body) & 0xffffffff != crc:
            sys.exit('bad CRC in chunk %r' % kind)
        if kind == b'IHDR':
            ihdr = struct.unpack('>IIBBBBB', body)
        elif kind == b'IDAT':
            idat += body
        elif kind == b'IEND':
            break
        pos += 12 + n
    w, h, depth, ctype, _, _, interlace = ihdr
    if depth != 8 or ctype not in (2, 6) or interlace:
        sys.exit('unexpected IHDR %r' % (ihdr,))
    c = 3 if ctype == 2 else 4
    raw = zlib.decompress(idat)
    stride = w * c
    if len(raw) != h * (stride + 1):
        sys.exit('%d bytes inflated, %d expected' % (len(raw), h * (stride + 1)))
    out, prev = [], bytearray(stride)
    for y in range(h):
        f = raw[y * (stride + 1)]
        line = bytearray(raw[y * (stride + 1) + 1:(y + 1) * (stride + 1)])
        for i in range(stride):
            a = line[i - c] if i >= c else 0
            b = prev[i]
            d = prev[i - c] if i >= c else 0
            if f == 0:
                p = 0
            elif f == 1:
                p = a
            elif f == 2:
                p = b
            elif f == 3:
                p = (a + b) // 2
            elif f == 4:
                q = a + b - d
                pa, pb, pc = abs(q - a), abs(q - b), abs(q - d)
                p = a if pa <= pb and pa <= pc else b if pb <= pc else d
            else:
                sys.exit('filter type %d' % f)
            line[i] = (line[i] + p) & 255
        out.append(bytes(line))
        prev = line
    return w, h, c, out


def main():
    png, rgba, W, H = sys.argv[1], sys.argv[2], int(sys.argv[3]), int(sys.argv[4])
    alpha = '--alpha' in sys.argv
    w, h, c, rows = decode(png)
    if (w, h, c) != (W, H, 4 if alpha else 3):
        sys.exit('PNG is %d x %d x %d' % (w, h, c))
    fl = struct.unpack('<%df' % (W * H * 4), open(rgba, 'rb').read())
    bad = 0
    for y in range(H):
        src = H - 1 - y                           # the raw file's rows go bottom to top
        for x in range(W):
            px = fl[4 * (src * W + x):4 * (src * W + x) + 4]
            if alpha:
                a = 0.0 if px[3] < 0 else 1.0 if px[3] > 1 else px[3]
                want = [to_byte(f32(px[k] / a) if a > 0 else 0.0) for k in range(3)] + [int(f32(f32(a * 255.0) + 0.5))]
            else:
                want = [to_byte(px[k]) for k in range(3)]
            got = rows[y][c * x:c * x + c]
            bad += sum(1 for k in range(c) if got[k] != want[k])
    print(bad)
    sys.exit(1 if bad else 0)


main()
