# Truth against prediction of the next sample's v, a, j on one test motion, and the
# prediction error below each (thesis figures 3-3..3-7); with several predictions of
# the same motion (other models, or other (alpha, gamma) of eq. 3-3), the truth of the
# first file against each of them, one colour per file (thesis figure 5-4).
#
#   gnuplot -e "in='pred.csv'; out='pred.png'" prediction.gp
#   gnuplot -c prediction.gp pred.csv pred.png
#   gnuplot -e "files='a.csv b.csv'; labels='\"alpha 0\" \"alpha 0.2\"'; out='cmp.png'" prediction.gp
# Several files are given as a blank-separated list (double quotes group words, as
# gnuplot's word() reads them), their legend labels likewise (default: the file), or
# as arrays file[] and label[] (what twin plot passes: any path, any label).
# Optional: ttl (title), unit ('deg' or 'mm'), squared=1 (error y_p^2 - y_r^2 as in
# figure 3-7, which is <= 0 exactly where the prediction is conservative), w, h.
# Input: CSVs of `twin evaluate --predictions DIR`, of one motion (as many rows):
#   sample,progress,v,v_pred,a,a_pred,j,j_pred   (after '#' comment lines)

if (!exists("in") && exists("ARGC") && ARGC >= 1) in = ARG1
if (!exists("out") && exists("ARGC") && ARGC >= 2) out = ARG2
if (!exists("file") && exists("in")) { array file[1]; file[1] = in }
if (!exists("file") && exists("files")) {
  array file[words(files)]
  do for [k = 1:|file|] { file[k] = word(files, k) }
}
if (!exists("file") || !exists("out")) { print "prediction.gp: set in='FILE.csv' (or files='A.csv B.csv') and out='FILE.png'"; exit status 1 }
n = |file|
if (!exists("label")) {
  array label[n]
  do for [k = 1:n] { label[k] = exists("labels") && words(labels) >= k ? word(labels, k) : file[k] }
}
if (!exists("ttl")) ttl = n == 1 ? file[1] : "predictions"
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
# The error of quantity q in the current row, as the error panels show it.
err(q) = squared ? column(q . "_pred")**2 - column(q)**2 : column(q . "_pred") - column(q)
# One prediction is red and dashed against the truth as in chapter 3; several get a
# colour and dash each, and their errors the same colour (one is green, as before).
palette = "#d62728 #2ca02c #ff7f0e #9467bd #8c564b #e377c2 #17becf #bcbd22"
colour(k) = word(palette, (k - 1) % words(palette) + 1)
dash(k) = (k - 1) % 4 + 2
error_colour(k) = n == 1 ? "#2ca02c" : colour(k)
# The labels are the user's text (model names hold underscores): not enhanced.
if (n > 1) { set key noenhanced }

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
  plot file[1] using ($1 * dt):(column(q)) with lines lw 2 lc rgb "#1f3b73" title (n == 1 ? sprintf("%s_r (truth)", q) : "truth"), \
       for [f = 1:n] file[f] using ($1 * dt):(column(q . "_pred")) with lines dt dash(f) lw 2 lc rgb colour(f) \
         title (n == 1 ? sprintf("%s_p (prediction)", q) : label[f])

  set tmargin at screen ym - 0.012
  set bmargin at screen y0
  set format x "%g"
  set xlabel "time [s]" offset 0, 0.8
  # The tics cover every file's error.
  lowest = NaN
  highest = NaN
  do for [f = 1:n] {
    stats file[f] using (err(q)) nooutput
    lowest = (lowest != lowest || STATS_min < lowest) ? STATS_min : lowest
    highest = (highest != highest || STATS_max > highest) ? STATS_max : highest
  }
  set ytics nice(highest - lowest)
  set ylabel (squared ? sprintf("%s_p^2 - %s_r^2", q, q) : sprintf("%s_p - %s_r [%s]", q, q, u))
  # Several errors are told apart by the colours of the legend above: no legend of
  # their own (an empty one would still draw its box).
  if (n > 1 && !squared) { set key off }
  plot for [f = 1:n] file[f] using ($1 * dt):(err(q)) with lines lc rgb error_colour(f) \
         title (n > 1 ? "" : squared ? "squared error (<= 0: conservative)" : "error"), \
       0 with lines lc rgb "black" dt 3 title (n > 1 && squared ? "<= 0: conservative" : "")
  set ytics autofreq
  set key on
}
unset multiplot
set output
