#!/usr/bin/env python3
"""Writes the hand-made regression inputs under tests/fuzz_regressions/TARGET/.

The original crashing inputs of the first fuzz runs (README, Fuzzing) were not kept,
so each finding is rebuilt here as the smallest file that reaches the same unchecked
allocation, byte by byte; a few malformed inputs for the other parsers sit beside
them. Each NAME.bin has a NAME.expect that tests/fuzz_regressions.rs checks (see its
doc). Run from anywhere: `python3 tests/fuzz_regressions/handmade.py`. The .bin files
are committed; rerunning writes the same bytes.
"""
import os
import struct

HERE = os.path.dirname(os.path.abspath(__file__))


def put(target, name, data, expect):
    d = os.path.join(HERE, target)
    os.makedirs(d, exist_ok=True)
    with open(os.path.join(d, name + ".bin"), "wb") as f:
        f.write(data)
    with open(os.path.join(d, name + ".expect"), "w") as f:
        f.write(expect + "\n")


def las_header(minor, point_format, header_size, data_offset, n_vlrs):
    """A LAS 1.<minor> public header block: no points, scale 0.01, zero bounds."""
    h = bytearray()
    h += b"LASF"
    h += struct.pack("<HH", 0, 0)  # file source id, global encoding
    h += bytes(16)  # GUID
    h += struct.pack("<BB", 1, minor)
    h += b"tetto".ljust(32, b"\0")  # system identifier
    h += b"handmade.py".ljust(32, b"\0")  # generating software
    h += struct.pack("<HH", 1, 2026)  # creation day, year
    h += struct.pack("<HIIBH", header_size, data_offset, n_vlrs, point_format, 20)
    h += struct.pack("<I", 0)  # legacy point count
    h += struct.pack("<5I", 0, 0, 0, 0, 0)  # legacy points by return
    h += struct.pack("<3d", 0.01, 0.01, 0.01)  # scale
    h += struct.pack("<3d", 0.0, 0.0, 0.0)  # offset
    h += struct.pack("<6d", 0.0, 0.0, 0.0, 0.0, 0.0, 0.0)  # max/min x, y, z
    assert len(h) == 227
    return h


def las_evlr_2_62():
    """LAS 1.4, no points, one EVLR right after the header whose u64 length says 2^62
    bytes: `las` 0.11 allocated that length before reading the record (an abort)."""
    header_size = 375
    h = las_header(4, 0, header_size, header_size, 0)
    h += struct.pack("<Q", 0)  # start of waveform data
    h += struct.pack("<QI", header_size, 1)  # start of first EVLR, number of EVLRs
    h += struct.pack("<Q", 0)  # point count
    h += struct.pack("<15Q", *([0] * 15))  # points by return
    assert len(h) == header_size
    evlr = bytearray()
    evlr += struct.pack("<H", 0)  # reserved
    evlr += b"tetto".ljust(16, b"\0")  # user id
    evlr += struct.pack("<H", 1)  # record id
    evlr += struct.pack("<Q", 1 << 62)  # record length after header
    evlr += b"2^62 bytes".ljust(32, b"\0")  # description
    return bytes(h + evlr)


def laz_chunk_table_1e9():
    """LAS 1.2 point format 0, compressed: a LASzip VLR (point-wise chunked, one
    Point10 item), then the point data, which is only the i64 offset of the chunk
    table; the table's header claims 10^9 chunks. `laz` 0.13 reserved room for the
    u32 count before reading one entry (16 GB)."""
    laszip = bytearray()
    laszip += struct.pack("<HH", 2, 0)  # compressor: point-wise chunked; coder
    laszip += struct.pack("<BBH", 2, 2, 0)  # LASzip version 2.2.0
    laszip += struct.pack("<II", 0, 50_000)  # options, chunk size
    laszip += struct.pack("<qq", -1, -1)  # special EVLRs: none
    laszip += struct.pack("<H", 1)  # one item
    laszip += struct.pack("<HHH", 6, 20, 2)  # Point10, 20 bytes, version 2
    vlr = bytearray()
    vlr += struct.pack("<H", 0)  # reserved
    vlr += b"laszip encoded".ljust(16, b"\0")
    vlr += struct.pack("<HH", 22204, len(laszip))
    vlr += b"LASzip".ljust(32, b"\0")
    vlr += laszip
    data_offset = 227 + len(vlr)
    h = las_header(2, 0x80, 227, data_offset, 1)
    table = data_offset + 8
    body = struct.pack("<q", table) + struct.pack("<II", 0, 1_000_000_000)
    return bytes(h + vlr + body)


def tiff_entry(tag, typ, count, value):
    return struct.pack("<HHII", tag, typ, count, value)


def geotiff(scale_count, nodata_count):
    """A little-endian 1 x 1 float32 strip TIFF georeferenced by ModelPixelScale (with
    `scale_count` values claimed; 3 are there) and ModelTiepoint, plus a GDAL_NODATA
    tag claiming `nodata_count` characters when that is not None."""
    SHORT, LONG, ASCII, DOUBLE = 3, 4, 2, 12
    n_entries = 12 if nodata_count is None else 13
    pixel = 8 + 2 + 12 * n_entries + 4
    tie = pixel + 4
    scale = tie + 6 * 8
    entries = [
        tiff_entry(256, SHORT, 1, 1),  # ImageWidth
        tiff_entry(257, SHORT, 1, 1),  # ImageLength
        tiff_entry(258, SHORT, 1, 32),  # BitsPerSample
        tiff_entry(259, SHORT, 1, 1),  # Compression: none
        tiff_entry(262, SHORT, 1, 1),  # Photometric: min is black
        tiff_entry(273, LONG, 1, pixel),  # StripOffsets
        tiff_entry(277, SHORT, 1, 1),  # SamplesPerPixel
        tiff_entry(278, SHORT, 1, 1),  # RowsPerStrip
        tiff_entry(279, LONG, 1, 4),  # StripByteCounts
        tiff_entry(339, SHORT, 1, 3),  # SampleFormat: float
        tiff_entry(33550, DOUBLE, scale_count, scale),  # ModelPixelScale
        tiff_entry(33922, DOUBLE, 6, tie),  # ModelTiepoint
    ]
    if nodata_count is not None:
        entries.append(tiff_entry(42113, ASCII, nodata_count, pixel))  # GDAL_NODATA
    b = bytearray(b"II*\0" + struct.pack("<I", 8))
    b += struct.pack("<H", n_entries) + b"".join(entries) + struct.pack("<I", 0)
    assert len(b) == pixel
    b += struct.pack("<f", 1.5)
    b += struct.pack("<6d", 0.0, 0.0, 0.0, 85000.0, 447000.0, 0.0)
    b += struct.pack("<3d", 1.0, 1.0, 0.0)
    return bytes(b)


def geotiff_pixel_scale_1e9():
    """ModelPixelScale (DOUBLE) says 10^9 values (8 GB). `tiff` 0.11 with
    `Limits::unlimited()` allocated whatever a tag's count says; tetto reads this tag
    after it has set its file-size bound."""
    return geotiff(1_000_000_000, None)


def geotiff_nodata_1e9():
    """A sane ModelPixelScale and a GDAL_NODATA (ASCII) tag claiming 10^9 bytes."""
    return geotiff(3, 1_000_000_000)


def wkb_polygon_rings_1e9():
    """Harness mode 0 (raw bytes to both readers), then a little-endian WKB Polygon
    claiming 10^9 rings in the 4 bytes that follow (EWKB Polygon Z, which both
    readers take)."""
    return bytes([0]) + struct.pack("<BII", 1, 3 | 0x80000000, 1_000_000_000)


def wkb_ring_points_1e9():
    """Mode 0, a little-endian EWKB MultiPolygon Z with SRID 28992: one polygon, one
    ring claiming 10^9 points, and then one point's worth of bytes."""
    multi_z_srid = 6 | 0x80000000 | 0x20000000
    poly_z = 3 | 0x80000000
    b = struct.pack("<BIiI", 1, multi_z_srid, 28992, 1)
    b += struct.pack("<BII", 1, poly_z, 1)
    b += struct.pack("<I", 1_000_000_000) + struct.pack("<3d", 1.0, 2.0, 3.0)
    return bytes([0]) + b


def footprints_deep_nesting():
    """GeoJSON whose first feature's coordinates are nested 1,000 arrays deep: a
    recursive parser without a depth limit would overflow the stack."""
    return (
        b'{"type":"FeatureCollection","features":[{"type":"Feature","properties":{},'
        b'"geometry":{"type":"Polygon","coordinates":'
        + b"[" * 1_000
        + b"]" * 1_000
        + b"}}]}"
    )


def footprints_bad_ring():
    """GeoJSON with one feature whose Polygon ring holds a string, not positions."""
    return (
        b'{"type":"FeatureCollection","features":[{"type":"Feature","id":"A",'
        b'"properties":{},"geometry":{"type":"Polygon",'
        b'"coordinates":[["not a position"]]}}]}'
    )


def footprints_truncated_gpkg():
    """A GeoPackage cut off after the first 100 bytes of its SQLite header."""
    b = bytearray(b"SQLite format 3\0")
    b += struct.pack(">HBBBBBB", 4096, 1, 1, 0, 64, 32, 32)
    b += struct.pack(">IIIIIIIIIIII", 1, 100, 0, 0, 1, 4, 0, 0, 0, 1, 0, 0)
    b += bytes(100 - len(b))
    return bytes(b)


def main():
    put("las", "evlr_length_2_62", las_evlr_2_62(), "error: extended VLR at byte 375 claims 4611686018427387904 bytes")
    put("las", "laz_chunk_table_1e9", laz_chunk_table_1e9(), "error: the LAZ chunk table claims 1000000000 chunks")
    put("geotiff", "pixel_scale_count_1e9", geotiff_pixel_scale_1e9(), "error: the ModelPixelScaleTag tag claims more values than a file of 234 bytes can hold")
    put("geotiff", "nodata_count_1e9", geotiff_nodata_1e9(), "error: the GdalNodata tag claims more values than a file of 246 bytes can hold")
    put("wkb", "polygon_rings_1e9", wkb_polygon_rings_1e9(), "error: 1000000000 rings at byte 5 cannot fit")
    put("wkb", "ring_points_1e9", wkb_ring_points_1e9(), "error: 1000000000 points at byte 22 cannot fit")
    put("footprints", "deep_nesting", footprints_deep_nesting(), "error: not valid JSON: recursion limit exceeded")
    put("footprints", "bad_ring", footprints_bad_ring(), "error: feature 0 ('A'): position is not an array")
    put("footprints", "truncated_gpkg", footprints_truncated_gpkg(), "error: geopackage query failed: database disk image is malformed")


if __name__ == "__main__":
    main()
