# tests/hostile/gen/common.sh — hostile inputs for every axcam command that
# reads a file (cases/common.tsv). Sourced by tests/hostile/run.sh with $IN
# (the folder to fill) and $AXCAM set; its own folder for this area.
#
# Valid inputs first, made by axcam itself (a small synthetic session, its
# camera, a map, Gray-code patterns), then broken copies of them: empty,
# truncated, bit-flipped, of the wrong kind, malformed JSON and PNG headers.

c=$IN
mkdir -p "$c"

# ---- valid inputs ----------------------------------------------------------------
"$AXCAM" synth --views 6 --seed 3 -o "$c/session" > /dev/null
"$AXCAM" synth --views 3 --seed 4 --dense 64 -o "$c/dense-session" > /dev/null
"$AXCAM" calibrate "$c/session/observations.json" --model central --linear-only -o "$c/cam.axc" > /dev/null
"$AXCAM" undistort "$c/cam.axc" --size 64x48 --export-map "$c/map.axm" > /dev/null
"$AXCAM" patterns --screen 64x32 -o "$c/patterns" > /dev/null
printf 'not a camera\n' > "$c/text.txt"

# ---- nothing usable: empty files, folders, devices -------------------------------
for ext in json axc axm png txt; do
    : > "$c/empty.$ext"
    mkdir -p "$c/folder.$ext"
done

# ---- broken parameter files (.axc) -----------------------------------------------
axc_size=$(stat -c %s "$c/cam.axc")
head -c $((axc_size / 2)) "$c/cam.axc" > "$c/truncated.axc"
head -c 3 "$c/cam.axc" > "$c/three-bytes.axc"
# one byte of the payload flipped: the file's checksum must catch it
cp "$c/cam.axc" "$c/bitflip.axc"
printf '\xff' | dd of="$c/bitflip.axc" bs=1 seek=$((axc_size / 2)) conv=notrunc status=none
# the magic changed
cp "$c/cam.axc" "$c/badmagic.axc"
printf 'XXXX' | dd of="$c/badmagic.axc" bs=1 seek=0 conv=notrunc status=none
cat "$c/cam.axc" "$c/cam.axc" > "$c/doubled.axc"   # trailing bytes after a valid file
cp "$c/map.axm" "$c/map-named.axc"                  # a map where a camera is expected
cp "$c/session/observations.json" "$c/json-named.axc"
head -c 4096 /dev/urandom > "$c/random.axc"

# ---- broken map file (.axm) ------------------------------------------------------
axm_size=$(stat -c %s "$c/map.axm")
head -c $((axm_size / 2)) "$c/map.axm" > "$c/truncated.axm"

# ---- broken observations (JSON) --------------------------------------------------
obs=$c/session/observations.json
obs_size=$(stat -c %s "$obs")
head -c $((obs_size / 2)) "$obs" > "$c/truncated.json"
cp "$c/cam.axc" "$c/axc-named.json"
printf '[1, 2, 3]\n' > "$c/array.json"
printf '"just a string"\n' > "$c/string.json"
printf '{"image_width": "wide", "image_height": 2048, "views": []}\n' > "$c/width-string.json"
printf '{"image_width": -5, "image_height": 2048, "views": []}\n' > "$c/width-negative.json"
printf '{"image_width": 1e999, "image_height": 2048, "views": []}\n' > "$c/width-huge.json"
printf '{"image_width": NaN, "image_height": 2048, "views": []}\n' > "$c/width-nan.json"
printf '{"image_width": 2448, "image_height": 2048}\n' > "$c/no-views.json"
printf '{"image_width": 2448, "image_height": 2048, "views": {}}\n' > "$c/views-object.json"
printf '{"image_width": 2448, "image_height": 2048, "views": [{"name": "v", "corners": [[0, 0, 1]]}]}\n' \
    > "$c/corner-short.json"
printf '{"image_width": 2448, "image_height": 2048, "views": [{"name": "v", "corners": [[0, 0, 1, 1e400]]}]}\n' \
    > "$c/corner-huge.json"
printf '{"image_width": 2448, "image_height": 2048, "views": [{"name": 7, "corners": []}]}\n' > "$c/name-number.json"
printf '{"image_width": 2448, "image_height": 2048, "views": [{"name": "\xff\xfe", "corners": []}]}\n' \
    > "$c/name-bad-utf8.json"
printf '{"image_width": 100, "image_width": 2448, "image_height": 2048, "views": []}\n' > "$c/duplicate-key.json"
printf '{"image_width": 2448, "image_height": 2048, "views": []}\n' > "$c/no-corners.json"
printf '{"image_width": 2448,\0 "image_height": 2048, "views": []}\n' > "$c/nul-byte.json"
head -c 4096 /dev/urandom > "$c/random.json"
# 100000 nested arrays (closed) and 100000 open ones: a recursive parser or
# destructor overflows its stack
printf '%*s' 100000 '' | tr ' ' '[' > "$c/deep-open.json"
{ printf '{"views": '; printf '%*s' 100000 '' | tr ' ' '['; printf '%*s' 100000 '' | tr ' ' ']'; printf '}'; } \
    > "$c/deep-closed.json"

# ---- broken ground truth (a session folder with truth.json, test_points.json) ----
truth_copy() {  # truth_copy NAME: a copy of the valid session to break
    mkdir -p "$c/$1"
    cp "$c/session/"*.json "$c/$1/"
}
truth_copy truth-truncated
head -c 200 "$c/session/truth.json" > "$c/truth-truncated/truth.json"
truth_copy truth-no-test-points
rm "$c/truth-no-test-points/test_points.json"
truth_copy truth-empty
: > "$c/truth-empty/truth.json"
truth_copy truth-not-rotation
sed -i '0,/"R": \[[-0-9.e]*/s//"R": [7/' "$c/truth-not-rotation/truth.json"
truth_copy truth-test-points-wrong
printf '{"points": [{"X": 0, "Y": 0, "Z": 1, "direction": "yes", "depth_m": 1, "u": 0, "v": 0}]}\n' \
    > "$c/truth-test-points-wrong/test_points.json"
truth_copy truth-lens-string
sed -i '0,/"cx": [-0-9.e]*/s//"cx": "middle"/' "$c/truth-lens-string/truth.json"
truth_copy truth-deep
cp "$c/deep-closed.json" "$c/truth-deep/truth.json"

# ---- broken calibration report (eval --report) -----------------------------------
printf '{"views": [{"name": "view_000", "used": true, "pose": {"R": [1, 0], "t": [0, 0, 1]}}]}\n' \
    > "$c/report-short-pose.json"
printf '{"views": "none"}\n' > "$c/report-views-string.json"

# ---- broken pattern description (decode --patterns) ------------------------------
mkdir -p "$c/patterns-truncated"
pj=$c/patterns/patterns.json
head -c $(($(stat -c %s "$pj") / 2)) "$pj" > "$c/patterns-truncated/patterns.json"

# ---- broken OCamCalib files (convert --from ocamcalib) ---------------------------
head -c 4096 /dev/urandom > "$c/random.txt"
printf '#polynomial\n5 1e999 0 0 0 0\n' > "$c/ocam-huge.txt"

# ---- images: garbage, truncated, impossible sizes --------------------------------
head -c 4096 /dev/urandom > "$c/garbage.png"
png=$c/patterns/pattern_000.png
head -c $(($(stat -c %s "$png") / 2)) "$png" > "$c/truncated.png"
cp "$c/cam.axc" "$c/axc-named.png"
# A PNG signature and an IHDR chunk (with its CRC) of the given size, and one
# IDAT chunk of a few zero bytes: what a decoder sees before any pixel.
png_header() {  # png_header W H FILE
    python3 - "$@" << 'EOF'
import struct, sys, zlib
w, h, path = int(sys.argv[1]), int(sys.argv[2]), sys.argv[3]
def chunk(kind, data):
    return struct.pack(">I", len(data)) + kind + data + struct.pack(">I", zlib.crc32(kind + data) & 0xffffffff)
ihdr = struct.pack(">IIBBBBB", w, h, 8, 0, 0, 0, 0)
with open(path, "wb") as f:
    f.write(b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", ihdr) + chunk(b"IDAT", zlib.compress(b"\0" * 64)) +
            chunk(b"IEND", b""))
EOF
}
png_header 0 0 "$c/zero-size.png"
png_header 100000 100000 "$c/huge-size.png"
png_header 2147483647 1 "$c/wide.png"
mkdir -p "$c/images-garbage"
cp "$c/garbage.png" "$c/images-garbage/a.png"
cp "$c/zero-size.png" "$c/images-garbage/b.png"

# ---- files of the wrong kind above the parameter file's size limit ---------------
"$AXCAM" undistort "$c/cam.axc" --size 160x120 --export-map "$c/map-big.axm" > /dev/null
cp "$c/session/truth.json" "$c/big.json"

# ---- capture sessions to resume (capture --resume) over the emulated rig ---------
# One 64x48 camera, /dev/video0 (tests/emul/fake_rig.hpp); a session of one
# saved frame, and broken copies of its manifest.
printf '{"cameras": [{"path": "/dev/video0", "sizes": [[64, 48]]}]}\n' > "$c/rig.json"
manifest() {  # manifest SET CAMERA WIDTH BOARD
    cat << JSON
{"axcam_capture": 1, "board": "$4", "trigger": "",
 "cameras": [{"device": "/dev/video0", "card": "Fake camera 0", "bus_info": "fake:0", "format": "GREY",
              "width": $3, "height": 48, "fps": 30.0}],
 "frames": [{"set": $1, "camera": $2, "file": "cam0/000000.png", "sequence": 0, "timestamp_ns": 1000,
             "trigger_ns": 0, "edge_width_px": 0.0, "corners": [[0, 0, 10, 10]]}]}
JSON
}
for s in good truncated width-string camera-unknown set-max set-float other-board folder long-name; do
    mkdir -p "$c/capture-$s"
done
manifest 0 0 64 charuco:5x4:0.04 > "$c/capture-good/manifest.json"
head -c 100 "$c/capture-good/manifest.json" > "$c/capture-truncated/manifest.json"
manifest 0 0 '"wide"' charuco:5x4:0.04 > "$c/capture-width-string/manifest.json"
manifest 0 5 64 charuco:5x4:0.04 > "$c/capture-camera-unknown/manifest.json"
manifest 2147483647 0 64 charuco:5x4:0.04 > "$c/capture-set-max/manifest.json"
manifest 1e300 0 64 charuco:5x4:0.04 > "$c/capture-set-float/manifest.json"
# a frame file whose number is no set number (too long for one)
cp "$c/capture-good/manifest.json" "$c/capture-long-name/"
mkdir -p "$c/capture-long-name/cam0"
: > "$c/capture-long-name/cam0/123456789012.png"
manifest 0 0 64 checkerboard:9x6:0.02 > "$c/capture-other-board/manifest.json"
mkdir -p "$c/capture-folder/manifest.json"
