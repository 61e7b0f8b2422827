# Inputs of the "outputs" cases (all outputs of one command or none,
# docs/promises.md): a synthetic session, a camera calibrated from it, a
# picture through that camera, and observations too few to calibrate.
$AXCAM synth --views 8 -o "$IN/s" > /dev/null
$AXCAM calibrate "$IN/s/observations.json" --model central --dist-order 4 -o "$IN/cam.axc" > /dev/null
$AXCAM render "$IN/cam.axc" --supersampling 1 -o "$IN/room.png" > /dev/null
cat > "$IN/two_corners.json" <<'JSON'
{"image_width": 640, "image_height": 480, "views": [{"name": "v", "corners": [[0, 0, 1, 1], [0.1, 0, 2, 1]]}]}
JSON
