#!/usr/bin/env python3
"""Copies the XMP packet (an APP1 segment) of one JPEG into another.

gdal_translate keeps a JPEG's EXIF but drops its XMP, where DJI stores the flight-controller
values glvl reads (drone-dji:RelativeAltitude, GimbalYawDegree). Standard library only.
Usage: copy_xmp.py SOURCE.jpg TARGET.jpg
"""
import struct
import sys

XMP_ID = b"http://ns.adobe.com/xap/1.0/\x00"


def segments(data):
    """Yields (offset, marker, payload) for the header segments before the image data."""
    assert data[:2] == b"\xff\xd8", "not a JPEG"
    pos = 2
    while pos + 4 <= len(data) and data[pos] == 0xFF:
        marker = data[pos + 1]
        if marker == 0xDA:  # start of scan: header segments end here
            return
        (length,) = struct.unpack(">H", data[pos + 2 : pos + 4])
        yield pos, marker, data[pos + 4 : pos + 2 + length]
        pos += 2 + length


def main(source, target):
    src = open(source, "rb").read()
    xmp = [p for _, m, p in segments(src) if m == 0xE1 and p.startswith(XMP_ID)]
    if not xmp:
        sys.exit(f"{source}: no XMP packet")
    dst = open(target, "rb").read()
    # Insert after the last APP0/APP1 segment of the target (after JFIF and EXIF).
    insert = 2
    for pos, marker, payload in segments(dst):
        if marker in (0xE0, 0xE1):
            insert = pos + 4 + len(payload)
    segment = b"\xff\xe1" + struct.pack(">H", len(xmp[0]) + 2) + xmp[0]
    open(target, "wb").write(dst[:insert] + segment + dst[insert:])


if __name__ == "__main__":
    main(*sys.argv[1:3])
