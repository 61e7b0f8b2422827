# messages.sh — inputs of the "messages" cases (what axcam says, and that it
# drops, overwrites or truncates nothing quietly). Sourced with $IN (an empty
# folder) and $AXCAM set.

# A camera: OCamCalib's 748x480 fisheye (examples/ocamcalib_fisheye2.txt).
cat > "$IN/ocam.txt" <<'OCAM'
# polynomial coefficients for the DIRECT mapping function
5 -2.063866e+02 0.000000e+00 2.165610e-03 -4.495456e-06 1.810639e-08
# polynomial coefficients for the inverse mapping function
12 293.052431 151.538629 -11.130942 27.892086 7.952091 -1.062672 10.373416 1.171771 -6.054173 0.762221 3.136665 0.865190
# center: "row" and "column"
241.019976 385.783141
# affine parameters "c", "d", "e"
0.998881 -0.042038 0.045079
# image size: "height" and "width"
480 748
OCAM
$AXCAM convert --from ocamcalib "$IN/ocam.txt" -o "$IN/cam.axc" > /dev/null
$AXCAM undistort "$IN/cam.axc" --export-map "$IN/view.axm" > /dev/null

# Two images of one name in two folders (undistort would write one file).
$AXCAM render "$IN/cam.axc" --supersampling 1 -o "$IN/d1/room.png" > /dev/null
mkdir -p "$IN/d2"
cp "$IN/d1/room.png" "$IN/d2/room.png"

# A session of the default lens (2448x2048) with one rendered view, and a
# folder where a 64x48 image comes first by name.
$AXCAM synth --views 1 --seed 2 --render charuco -o "$IN/s" > /dev/null 2>&1
$AXCAM patterns --screen 64x48 -o "$IN/pat" > /dev/null
mkdir -p "$IN/sizes"
cp "$IN/pat/$(ls "$IN/pat" | grep '\.png$' | head -1)" "$IN/sizes/a_small.png"
cp "$IN/s/images/view_000.png" "$IN/sizes/b.png"
cp "$IN/s/images/view_000.png" "$IN/sizes/c.png"

# Images that cannot be read: not an image, a PNG cut short, none at all;
# and one that reads but shows no board.
echo "not an image" > "$IN/junk.png"
head -c 2000 "$IN/d1/room.png" > "$IN/cut.png"
cp "$IN/sizes/a_small.png" "$IN/blank.png"

# Files that are not what a command reads.
echo hello > "$IN/hello.txt"
printf '{"image_width": 100, "image_height": 100, "views": []}\n' > "$IN/none.json"

# A session that the OCamCalib camera does not fit (Ceres then logs warnings),
# and one whose calibration about the pixel (0, 0) has a singular covariance.
$AXCAM synth --views 12 --seed 5 -o "$IN/twelve" > /dev/null
$AXCAM synth --views 6 --seed 1 -o "$IN/six" > /dev/null
