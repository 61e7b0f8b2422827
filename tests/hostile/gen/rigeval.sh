# rigeval.sh — inputs of the "rigeval" cases (axcam eval --rig: the array
# test of a calibrated rig). Sourced with $IN (an empty folder) and $AXCAM set.

$AXCAM synth --rig ring:6 -o "$IN/R" > /dev/null
$AXCAM calibrate --rig "$IN/R" -o "$IN/out" > /dev/null
$AXCAM synth --rig ring:3 -o "$IN/R3" > /dev/null           # the truth of another rig
$AXCAM synth --lens fullframe16mm --views 3 -o "$IN/ff" > /dev/null  # 3000x2000 px images

# camera 1 calibrated alone: no RIG_POSE record
mkdir -p "$IN/nopose"
cp "$IN"/out/cam*.axc "$IN/out/rig.json" "$IN/nopose/"
$AXCAM calibrate "$IN/R/cam1/observations.json" -o "$IN/nopose/cam1.axc" > /dev/null

# cameras 1 and 2 listed in each other's place: their rig indices disagree
mkdir -p "$IN/swapped"
sed -e 's/"cam1\.axc"/"..\/out\/TWO"/; s/"cam2\.axc"/"..\/out\/cam1.axc"/; s/"\.\.\/out\/TWO"/"..\/out\/cam2.axc"/' \
    -e 's/"cam\([03-9]\)\.axc"/"..\/out\/cam\1.axc"/g' "$IN/out/rig.json" > "$IN/swapped/rig.json"

# camera 0's test observations naming a set twice
perl -MJSON::PP -e '
    open(my $f, "<", $ARGV[0]) or die "$ARGV[0]: $!";
    my $j = JSON::PP->new->decode(do { local $/; <$f> });
    push @{$j->{views}}, $j->{views}[0];
    open(my $g, ">", $ARGV[1]) or die "$ARGV[1]: $!";
    print $g JSON::PP->new->canonical->encode($j);' "$IN/R/cam0/test_observations.json" "$IN/dupe.json"
