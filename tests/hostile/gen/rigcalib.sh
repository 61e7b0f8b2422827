# tests/hostile/gen/rigcalib.sh — inputs for axcam calibrate --rig
# (cases/rigcalib.tsv): a small synthetic ring of three cameras, then copies
# of one camera's observations that break the rig: sets renamed (it shares
# none), a set named twice, two views only.

r=$IN
"$AXCAM" synth --rig ring:3 --views 5 --seed 2 -o "$r/ring" > /dev/null
obs1=$r/ring/cam1/observations.json
sed 's/"name": "set_/"name": "other_/' "$obs1" > "$r/renamed.json"
# The second view takes the first one's name.
awk '/"name":/ { n++; if (n == 1) first = $0; if (n == 2) { print first; next } } { print }' "$obs1" > "$r/twice.json"
# Two views of six corners: too few to calibrate this camera alone.
{
    printf '{"image_width": 2448, "image_height": 2048, "views": [\n'
    for v in 000 001; do
        printf '{"name": "set_%s", "corners": [' "$v"
        printf '[0,0,100,100],[0.04,0,140,100],[0.08,0,180,101],[0,0.04,100,140],[0.04,0.04,141,141],[0.08,0.04,182,142]]}'
        [ "$v" = 000 ] && printf ',\n'
    done
    printf ']}\n'
} > "$r/two-views.json"
mkdir -p "$r/empty-session"
