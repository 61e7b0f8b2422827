# tests/hostile/gen/gate.sh — inputs of the "gate" cases (cases/gate.tsv): the
# result gate of axcam calibrate (docs/calibration.md, "The result gate").
# Sourced with $IN and $AXCAM set; everything goes to $IN/gate.

g=$IN/gate
mkdir -p "$g"

# A good session on which --centre 0,0 converges to garbage (RMS ~174 px).
"$AXCAM" synth --seed 3 -o "$g/session" > /dev/null

# The same corners in an image said to be 1100 px wide (those beyond it
# dropped): a good fit, its principal point (~1227 px) outside the image.
perl -MJSON::PP -e '
    my $j = decode_json(do { local $/; <STDIN> });
    $j->{image_width} = 1100;
    $_->{corners} = [grep { $_->[2] <= 1099 } @{$_->{corners}}] for @{$j->{views}};
    $j->{views} = [grep { @{$_->{corners}} >= 20 } @{$j->{views}}];
    print encode_json($j);
' < "$g/session/observations.json" > "$g/cropped.json"

# Dense correspondences: no grid of corners, so the RMS is not judged.
"$AXCAM" synth --views 4 --seed 4 --dense 48 -o "$g/dense" > /dev/null
