# aprilgrid: Kalibr's AprilGrid board (aprilgrid:COLSxROWS:TAG:SPACING). Inputs: a
# rendered AprilGrid session of two views, one view mirrored (the board seen from
# behind), one doubled side by side (two boards), and a checkerboard session.
"$AXCAM" synth --views 2 --board 6x6 --square 0.088 --render aprilgrid:0.3 --seed 5 -o "$IN/ag" > /dev/null 2>&1
"$AXCAM" synth --views 1 --seed 5 --render checkerboard -o "$IN/cb" > /dev/null 2>&1
# A grey 8-bit PNG: undo the row filters, write it mirrored (each row reversed) and
# doubled (each row twice, side by side), unfiltered.
png_rows() {  # png_rows IN MIRRORED DOUBLED
    python3 - "$@" << 'EOF'
import struct, sys, zlib
src, mirrored, doubled = sys.argv[1:4]
data = open(src, "rb").read()
pos, idat, w, h = 8, b"", 0, 0
while pos < len(data):
    n, kind = struct.unpack(">I4s", data[pos:pos + 8])
    body = data[pos + 8:pos + 8 + n]
    if kind == b"IHDR":
        w, h, depth, colour = struct.unpack(">IIBB", body[:10])
        assert depth == 8 and colour == 0, "grey 8-bit PNGs only"
    if kind == b"IDAT":
        idat += body
    pos += 12 + n
raw, rows, prev = zlib.decompress(idat), [], bytearray(w)
for y in range(h):
    f, line = raw[y * (w + 1)], bytearray(raw[y * (w + 1) + 1:(y + 1) * (w + 1)])
    for x in range(w):
        a = line[x - 1] if x else 0
        b, c = prev[x], prev[x - 1] if x else 0
        if f == 1: line[x] = (line[x] + a) & 255
        elif f == 2: line[x] = (line[x] + b) & 255
        elif f == 3: line[x] = (line[x] + (a + b) // 2) & 255
        elif f == 4:
            p = a + b - c
            pa, pb, pc = abs(p - a), abs(p - b), abs(p - c)
            line[x] = (line[x] + (a if pa <= pb and pa <= pc else b if pb <= pc else c)) & 255
    rows.append(bytes(line))
    prev = line
def chunk(kind, body):
    return struct.pack(">I", len(body)) + kind + body + struct.pack(">I", zlib.crc32(kind + body) & 0xffffffff)
def write(path, rows):
    out = b"".join(b"\0" + r for r in rows)
    with open(path, "wb") as f:
        f.write(b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", struct.pack(">IIBBBBB", len(rows[0]), h, 8, 0, 0, 0, 0)) +
                chunk(b"IDAT", zlib.compress(out, 1)) + chunk(b"IEND", b""))
write(mirrored, [r[::-1] for r in rows])
write(doubled, [r + r for r in rows])
EOF
}
mkdir -p "$IN/mirrored" "$IN/two"
png_rows "$IN/ag/images/view_001.png" "$IN/mirrored/view_001.png" "$IN/two/view_001.png"
cp "$IN/ag/images/view_001.png" "$IN/mirrored/view_000.png"
