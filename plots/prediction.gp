# Truth against prediction of the next sample's v, a, j on one test motion, and the
# prediction error below each (thesis figures 3-3..3-7).
#
#   gnuplot -e "in='pred.csv'; out='pred.png'" prediction.gp
#   gnuplot -c prediction.gp pred.csv pred.png
# Optional: ttl (title), unit ('deg' or 'mm'), squared=1 (error y_p^2 - y_r^2 as in
# figure 3-7, which is <= 0 exactly where the prediction is conservative), w, h.
# Input: the CSV of `twin evaluate --predictions DIR`:
#   sample,progress,v,v_pred,a,a_pred,j,j_pred   (after '#' comment lines)

if (!exists("in") && exists("ARGC") && ARGC >= 1) in = ARG1
if (!exists("out") && exists("ARGC") && ARGC >= 2) out = ARG2
if (!exists("in") || !exists("out")) { print "prediction.gp: set in='FILE.csv' and out='FILE.png'"; exit status 1 }
if (!exists("ttl")) ttl = in
if (!exists("unit")) unit = 'deg'
if (!exists("squared")) squared = 0
if (!exists("w")) w = 1200
if (!exists("h")) h = 1500

if (strstrt(GPVAL_TERMINALS, "pngcairo") > 0) {
  set terminal pngcairo size w, h font ",10" linewidth 1.2
} else {
  set terminal png size w, h
}
set output out
set datafile separator comma

# One RSI cycle per sample: the thesis plots these motions against time.
dt = 0.004
set grid
set key top right opaque box
set lmargin at screen 0.10
set rmargin at screen 0.97

# The short error panels hold a few tics only: a 1-2-5 step for at most about six of them.
nice(r) = (r <= 0 ? 1 : (ns = 10**floor(log10(r / 4.0)), r / ns <= 6 ? ns : (r / ns <= 12 ? 2 * ns : (r / ns <= 30 ? 5 * ns : 10 * ns))))

set multiplot title ttl noenhanced font ",12"
quantities = "v a j"
names = "velocity acceleration jerk"
units = sprintf("%s/s %s/s^2 %s/s^3", unit, unit, unit)
# Each quantity gets a tall panel and a short error panel beneath it.
top = 0.95
block = 0.30
do for [k = 1:3] {
  q = word(quantities, k)
  u = word(units, k)
  y1 = top - (k - 1) * block
  ym = y1 - 0.175
  y0 = ym - 0.10

  set tmargin at screen y1
  set bmargin at screen ym
  set format x ""
  unset xlabel
  set ylabel sprintf("%s [%s]", q, u)
  plot in using ($1 * dt):(column(q)) with lines lw 2 lc rgb "#1f3b73" title sprintf("%s_r (truth)", q), \
       '' using ($1 * dt):(column(q . "_pred")) with lines dt 2 lw 2 lc rgb "#d62728" title sprintf("%s_p (prediction)", q)

  set tmargin at screen ym - 0.012
  set bmargin at screen y0
  set format x "%g"
  set xlabel "time [s]" offset 0, 0.8
  if (squared) {
    stats in using (column(q . "_pred")**2 - column(q)**2) nooutput
  } else {
    stats in using (column(q . "_pred") - column(q)) nooutput
  }
  set ytics nice(STATS_max - STATS_min)
  if (squared) {
    set ylabel sprintf("%s_p^2 - %s_r^2", q, q)
    plot in using ($1 * dt):(column(q . "_pred")**2 - column(q)**2) with lines lc rgb "#2ca02c" title "squared error (<= 0: conservative)", \
         0 with lines lc rgb "black" dt 3 notitle
  } else {
    set ylabel sprintf("%s_p - %s_r [%s]", q, q, u)
    plot in using ($1 * dt):(column(q . "_pred") - column(q)) with lines lc rgb "#2ca02c" title "error", \
         0 with lines lc rgb "black" dt 3 notitle
  }
  set ytics autofreq
}
unset multiplot
set output
