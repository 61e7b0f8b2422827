# tests/hostile/gen/hardsynth.sh — inputs of the hard-synth cases
# (cases/hardsynth.tsv): a small rendered fisheye190-vga session with blur,
# noise and JPEG, to detect with bad -j values.
# Sourced by tests/hostile/run.sh with $IN (the folder to fill) and $AXCAM set.

mkdir -p "$IN"
"$AXCAM" synth --lens fisheye190-vga --board 6x7 --square 0.06 --views 2 --render checkerboard \
    --blur 0.6:1.5 --image-noise 3 --jpeg 70 -o "$IN/vga" > /dev/null 2>&1
