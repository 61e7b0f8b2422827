# readers: inputs for the readers' caps, duplicate keys and repeated corners
# (docs/promises.md, "Reading files"). Sourced with $IN and $AXCAM set.
# Devices, FIFOs and files larger than a cap are made by the cases, in $OUT.

$AXCAM synth --views 8 --dense 40 -o "$IN/session" >/dev/null
$AXCAM calibrate "$IN/session/observations.json" -o "$IN/cam.axc" >/dev/null 2>&1
$AXCAM patterns --screen 64x32 -o "$IN/patterns" >/dev/null

# FILE KEY INSERT OUT: OUT is FILE with INSERT put before the first "KEY"
insert_before() {
    sed "0,/\"$2\"/s//$3\"$2\"/" "$1" > "$4"
}

# a duplicate key: nlohmann's parser keeps the last one (here a 100-px wide image)
insert_before "$IN/session/observations.json" image_height '"image_width": 100, ' "$IN/dup_width.json"
insert_before "$IN/session/dense.json" height_m '"width_m": 0.1, ' "$IN/dup_dense.json"
mkdir -p "$IN/dup_truth" "$IN/dup_points" "$IN/dup_patterns"
cp "$IN/session/"*.json "$IN/dup_truth/"
insert_before "$IN/session/truth.json" cx '"cx": 100, ' "$IN/dup_truth/truth.json"
cp "$IN/session/"*.json "$IN/dup_points/"
insert_before "$IN/session/test_points.json" u '"u": 1, ' "$IN/dup_points/test_points.json"
insert_before "$IN/patterns/patterns.json" cell_px '"cell_px": 9, ' "$IN/dup_patterns/patterns.json"

# view_000's first corner twice (one corner a line, as axcam writes them)
awk '!done && /^ *\[/ { print; print; done = 1; next } { print }' "$IN/session/observations.json" > "$IN/repeat.json"
