# Peak acceleration and jerk of each recorded motion against the payload, one line
# per pose (thesis figures 2-20 and 2-21).
#
#   gnuplot -e "in='peaks.csv'; out='peaks.png'" peaks.gp
#   gnuplot -c peaks.gp peaks.csv peaks.png
# Optional: ttl (title), unit ('deg' or 'mm'), w, h.
# Input: the CSV of `twin peaks`: pose,payload_kg,max_v,max_a,max_j (after '#' lines).

if (!exists("in") && exists("ARGC") && ARGC >= 1) in = ARG1
if (!exists("out") && exists("ARGC") && ARGC >= 2) out = ARG2
if (!exists("in") || !exists("out")) { print "peaks.gp: set in='FILE.csv' and out='FILE.png'"; exit status 1 }
if (!exists("ttl")) ttl = in
if (!exists("unit")) unit = 'deg'
if (!exists("w")) w = 1200
if (!exists("h")) h = 900

if (strstrt(GPVAL_TERMINALS, "pngcairo") > 0) {
  set terminal pngcairo size w, h font ",10" linewidth 1.2
} else {
  set terminal png size w, h
}
set output out
set datafile separator comma

# The poses in order of first appearance, so each gets its own line and colour.
poses = ""
stats in using (p = strcol("pose"), (strstrt(poses, " " . p . " ") == 0 ? poses = poses . " " . p . " " : 0), \
                column("payload_kg")) nooutput
npose = words(poses)
# Poses close to each other (transp and shorter, conf1 and conf2) draw on top of one
# another: a point shape per pose keeps both visible.
shape(k) = word("7 4 9 6 11 8 13 10", (k - 1) % 8 + 1) + 0

set grid
set key outside right top noenhanced
set xlabel "payload [kg]"
# Fit the data exactly, with a little air so the end points are not on the border.
set autoscale xfix
set offsets graph 0.02, graph 0.02, 0, 0
set multiplot layout 2, 1 title ttl noenhanced font ",12"
set ylabel sprintf("max |a| [%s/s^2]", unit)
plot for [k = 1:npose] in using "payload_kg":(strcol("pose") eq word(poses, k) ? column("max_a") : NaN) \
     with linespoints lw 2 pt shape(k) ps 1.4 title word(poses, k)
set ylabel sprintf("max |j| [%s/s^3]", unit)
plot for [k = 1:npose] in using "payload_kg":(strcol("pose") eq word(poses, k) ? column("max_j") : NaN) \
     with linespoints lw 2 pt shape(k) ps 1.4 title word(poses, k)
unset multiplot
set output
