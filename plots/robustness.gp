# The robustness sweep (`twin robustness`): per random cell, its controlled stops
# and its time ratio to the controller's PTP, against the cell's spread from our
# model. Several sweeps (spreads) in one file: concatenate their cells.csv rows.
#
#   gnuplot -e "in='cells.csv'; out='robustness.png'" robustness.gp
# Optional: ttl (title), w, h.
# Input: cells.csv (columns spread, stops, time_ratio_mean, time_ratio_max are used).

if (!exists("in") && exists("ARGC") && ARGC >= 1) in = ARG1
if (!exists("out") && exists("ARGC") && ARGC >= 2) out = ARG2
if (!exists("in") || !exists("out")) { print "robustness.gp: set in='cells.csv' and out='FILE.png'"; exit status 1 }
if (!exists("ttl")) ttl = in
if (!exists("w")) w = 1000
if (!exists("h")) h = 900

if (strstrt(GPVAL_TERMINALS, "pngcairo") > 0) {
  set terminal pngcairo size w, h font ",10" linewidth 1.2
} else {
  set terminal png size w, h
}
set output out
set datafile separator comma

# Every cell is a point; cells of one spread spread sideways a little so that
# equal values stay visible.
stats in using "spread" nooutput
lo = STATS_min
hi = STATS_max
pad = hi > lo ? 0.1 * (hi - lo) : 0.02
set xrange [lo - pad : hi + pad]
set grid
set key top left noenhanced
set multiplot layout 2, 1 title ttl noenhanced font ",12"
set ylabel "controlled stops per cell"
set yrange [-0.5 : *]
plot in using (column("spread") + pad * 0.4 * (column("cell") / 20.0 - 0.5)):"stops" with points pt 7 ps 1.4 lc rgb "#c0392b" title "stops"
set xlabel "spread of the cell from our model (scales within 1 +- spread)"
set ylabel "time ratio to the controller's PTP"
set yrange [*:*]
plot in using (column("spread") + pad * 0.4 * (column("cell") / 20.0 - 0.5)):"time_ratio_mean" with points pt 7 ps 1.2 lc rgb "#2471a3" title "mean over the cell's runs", \
     in using (column("spread") + pad * 0.4 * (column("cell") / 20.0 - 0.5)):"time_ratio_max" with points pt 2 ps 1.4 lc rgb "#7f8c8d" title "largest"
unset multiplot
set output
