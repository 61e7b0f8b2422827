# stats.sh — inputs of the "stats" cases (eval and report over nothing, in
# part, and --report files that are not calibration reports). Sourced with
# $IN (an empty folder) and $AXCAM set.

# A .axc with another rho_max (the RADII record, type 3), its CRC-32 redone:
# the same model, valid to that radius only.
stats_rho_max() {  # IN.axc OUT.axc RHO_MAX
    perl - "$@" <<'PERL'
use strict;
my ($in, $out, $rho) = @ARGV;
open(my $f, '<:raw', $in) or die "$in: $!";
my $b = do { local $/; <$f> };
close $f;
my $len = unpack('V', substr($b, 12, 4));
for (my $o = 16; $o < $len - 4;) {
    my ($type, $flags, $n) = unpack('vvV', substr($b, $o, 8));
    substr($b, $o + 16, 8) = pack('d<', $rho) if $type == 3;  # body: f64 rho_ref, f64 rho_max
    $o += 8 + $n;
}
my @t = map { my $c = $_; $c = $c & 1 ? 0xEDB88320 ^ ($c >> 1) : $c >> 1 for 1 .. 8; $c } 0 .. 255;
my $crc = 0xFFFFFFFF;
$crc = $t[($crc ^ ord(substr($b, $_, 1))) & 0xFF] ^ ($crc >> 8) for 0 .. $len - 5;
substr($b, $len - 4, 4) = pack('V', $crc ^ 0xFFFFFFFF);
open(my $g, '>:raw', $out) or die "$out: $!";
print $g $b;
close $g;
PERL
}

# Rewrite a JSON file through a perl expression on $j (the parsed document).
stats_json_edit() {  # IN.json OUT.json PERL_EXPRESSION
    perl -MJSON::PP -e '
        my ($in, $out, $code) = @ARGV;
        open(my $f, "<", $in) or die "$in: $!";
        my $j = JSON::PP->new->decode(do { local $/; <$f> });
        eval $code; die $@ if $@;
        open(my $g, ">", $out) or die "$out: $!";
        print $g JSON::PP->new->canonical->encode($j);' "$@"
}

$AXCAM synth --views 12 --seed 4 -o "$IN/s" > /dev/null
$AXCAM calibrate "$IN/s/observations.json" -o "$IN/cam.axc" --report "$IN/rep.json" > /dev/null
stats_rho_max "$IN/cam.axc" "$IN/tiny.axc" 1.5   # projects none of the truth's points
stats_rho_max "$IN/cam.axc" "$IN/half.axc" 500   # projects part of them

# the truth without test points at 0.3 m: that statistic is over nothing
mkdir -p "$IN/s03"
cp "$IN/s/observations.json" "$IN/s/truth.json" "$IN/s03/"
stats_json_edit "$IN/s/test_points.json" "$IN/s03/test_points.json" \
    '$j->{points} = [grep { $_->{direction} || $_->{depth_m} != 0.3 } @{$j->{points}}]'

# --report files that are no calibration report, or a broken one
printf '{"views": [' > "$IN/broken.json"
printf '[]\n' > "$IN/list.json"
stats_json_edit "$IN/rep.json" "$IN/r8.json" 'shift @{$j->{views}[2]{pose}{R}}'
stats_json_edit "$IN/rep.json" "$IN/nopose.json" 'delete $j->{views}[1]{pose}'
stats_json_edit "$IN/rep.json" "$IN/other.json" '$_->{name} = "other_$_->{name}" for @{$j->{views}}'
stats_json_edit "$IN/rep.json" "$IN/six.json" 'splice @{$j->{views}}, 6'
