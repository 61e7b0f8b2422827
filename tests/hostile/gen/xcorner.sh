# xcorner: images for Axcam's checkerboard detector (docs/detection.md):
# rendered views of a plain board, a blank image and a tiny one. Sourced with
# $IN and $AXCAM set.
$AXCAM synth --views 3 --board 9x6 --square 0.05 --render checkerboard -o "$IN/session" >/dev/null 2>&1
mkdir -p "$IN/mixed"
cp "$IN"/session/images/*.png "$IN/mixed/"
python3 - "$IN" <<'PY'
import sys, zlib, struct
def png(path, w, h, value):
    raw = b"".join(b"\0" + bytes([value]) * w for _ in range(h))
    def chunk(t, d): return struct.pack(">I", len(d)) + t + d + struct.pack(">I", zlib.crc32(t + d) & 0xffffffff)
    with open(path, "wb") as f:
        f.write(b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", struct.pack(">IIBBBBB", w, h, 8, 0, 0, 0, 0))
                + chunk(b"IDAT", zlib.compress(raw)) + chunk(b"IEND", b""))
png(sys.argv[1] + "/blank.png", 640, 480, 128)
png(sys.argv[1] + "/tiny.png", 40, 30, 200)
PY
