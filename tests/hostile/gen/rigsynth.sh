# tests/hostile/gen/rigsynth.sh — inputs of the synthetic-rig cases
# (cases/rigsynth.tsv): one small stereo rig, to compare a second run with.
# Sourced by tests/hostile/run.sh with $IN (the folder to fill) and $AXCAM set.

mkdir -p "$IN"
"$AXCAM" synth --rig stereo --views 4 --test-sets 2 --seed 5 -o "$IN/stereo" > /dev/null
