# The trade-off of the conservative objective's (alpha, gamma) (eq. 3-3): controlled
# stop rate against time ratio of every tuned pair, the Pareto front connected, and
# the pairs the thesis picked by hand labelled where they were tried: (0, 1.5)
# (chapter 5), (0.1, 0.4), (0.2, 1.5), (0.8, 0.22) and (0.75, 0.9) (figure 3-6).
#
#   gnuplot -e "in='front.csv'; out='front.png'" front.gp
#   gnuplot -c front.gp front.csv front.png
# Optional: ttl (title), w, h.
# Input: alpha,gamma,stop_rate,time_ratio,pareto (pareto = 1 on the front), after '#' lines.

if (!exists("in") && exists("ARGC") && ARGC >= 1) in = ARG1
if (!exists("out") && exists("ARGC") && ARGC >= 2) out = ARG2
if (!exists("in") || !exists("out")) { print "front.gp: set in='FILE.csv' and out='FILE.png'"; exit status 1 }
if (!exists("ttl")) ttl = in
if (!exists("w")) w = 1000
if (!exists("h")) h = 800

if (strstrt(GPVAL_TERMINALS, "pngcairo") > 0) {
  set terminal pngcairo size w, h font ",10" linewidth 1.2
} else {
  set terminal png size w, h
}
set output out
set datafile separator comma

# Tuned values come from a grid written with a few digits: match to 1e-6.
near(x, y) = abs(x - y) < 1e-6
picked(a, g) = (near(a, 0) && near(g, 1.5)) || (near(a, 0.1) && near(g, 0.4)) || (near(a, 0.2) && near(g, 1.5)) || \
               (near(a, 0.8) && near(g, 0.22)) || (near(a, 0.75) && near(g, 0.9))

# The front alone in a datablock: lines through filtered-out (NaN) points would be
# broken where the rows are interleaved, and smooth unique sorts it by time ratio.
set table $front separator comma
plot in using "time_ratio":"stop_rate" with table if (column("pareto") > 0.5)
unset table

set grid
set key top right opaque box noenhanced
set title ttl noenhanced font ",12"
set xlabel "time ratio (motion time / reference motion time)"
set ylabel "controlled stop rate"
# gnuplot 5.4 crashes on a labels plot whose every point is undefined: the thesis's
# pairs are only drawn when the sweep tried one of them. (stats honours the ranges:
# before they are set.)
stats in using (picked(column("alpha"), column("gamma")) ? 1 : 0) name "PICKED" nooutput
# Ranges from the data, never empty: one pair, or no pair that ever stopped, is
# a common sweep.
stats in using "time_ratio" name "X" nooutput
stats in using "stop_rate" name "Y" nooutput
dx = X_max - X_min
if (dx <= 0) dx = 0.02 * abs(X_max) + 1e-3
set xrange [X_min - 0.08 * dx : X_max + 0.08 * dx]
top = Y_max > 0 ? 1.15 * Y_max : 0.05
set yrange [-0.05 * top : top]
tried = 'plot in using "time_ratio":"stop_rate" with points pt 6 ps 1.2 lc rgb "#7f7f7f" title "(alpha, gamma) tried", ' . \
        '$front using 1:2 smooth unique with linespoints lw 2 pt 7 ps 1.3 lc rgb "#d62728" title "Pareto front"'
picks = ', in using "time_ratio":(picked(column("alpha"), column("gamma")) ? column("stop_rate") : NaN) ' . \
        'with points pt 4 ps 2.2 lw 2 lc rgb "#1f3b73" title "thesis''s hand-picked pairs", ' . \
        'in using "time_ratio":(picked(column("alpha"), column("gamma")) ? column("stop_rate") : NaN):' . \
        '(sprintf("(%g, %g)", column("alpha"), column("gamma"))) ' . \
        'with labels offset char 1.5, char 1 left textcolor rgb "#1f3b73" notitle'
eval(PICKED_sum > 0 ? tried . picks : tried)
set output
