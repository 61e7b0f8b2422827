# tests/hostile/gen/grosserrors.sh — inputs for cases/grosserrors.tsv: a
# synthetic session with a few corners grossly off (dropped by default and
# named by view), and copies where a third and four fifths of the corners
# are off (refused, not dropped wholesale). Sourced by tests/hostile/run.sh
# with $IN and $AXCAM set.

g=$IN/grosserrors
mkdir -p "$g"

"$AXCAM" synth --seed 5 -o "$g/session" > /dev/null

# Corner i of a chosen view moved by 5 + (7 i mod 15) px at the golden angle
# times i: deterministic, in every direction.
move() {
    perl -MJSON::PP -e '
        my ($pick) = @ARGV;
        my $j = decode_json(do { local $/; <STDIN> });
        my $n = 0;
        for my $v (@{$j->{views}}) {
            my $i = 0;
            for my $c (@{$v->{corners}}) {
                if (eval $pick) {
                    my $len = 5 + (7 * $n) % 15, $a = 2.39996 * $n;
                    $c->[2] += $len * cos($a);
                    $c->[3] += $len * sin($a);
                    ++$n;
                }
                ++$i;
            }
        }
        print encode_json($j);
    ' "$1" < "$g/session/observations.json"
}

move '($v->{name} eq "view_002" && $i % 20 == 3) || ($v->{name} eq "view_007" && $i % 25 == 4 && $i < 80)' > "$g/few.json"
move '$i % 3 == 0' > "$g/third.json"
move '$i % 5 != 0' > "$g/most.json"
