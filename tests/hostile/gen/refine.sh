# refine: the optional per-corner sigma_px of observations.json (fifth corner
# element, docs/host-files.md). Sourced with $IN and $AXCAM set.

$AXCAM synth --views 8 -o "$IN/session" >/dev/null
# every corner [X, Y, u, v] given a fifth element: a valid one, a negative one, a string
sed -E 's/^( *\[[^],]+,[^],]+,[^],]+,[^],]+)\]/\1, 0.02]/' "$IN/session/observations.json" > "$IN/sigma.json"
sed -E '0,/^( *\[[^],]+,[^],]+,[^],]+,[^],]+)\]/s//\1, -0.5]/' "$IN/session/observations.json" > "$IN/sigma_negative.json"
sed -E '0,/^( *\[[^],]+,[^],]+,[^],]+,[^],]+)\]/s//\1, "x"]/' "$IN/session/observations.json" > "$IN/sigma_string.json"
