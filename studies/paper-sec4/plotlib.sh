# Sourced by studies/paper-sec4/run and run-sec42: gnuplot snippets shared by the figures.
# CSV columns (1-based): t = 1; drone d (0-based) starts at 2 + 18 d with
# p(3) v(3) u(3) e(3) eta(3) rhat(3); r0 follows the 4 drones at 74..76.

# axes CSV OFFSET NAME UNIT [distinct]: three stacked panels x, y, z, four drones each.
# "distinct" draws the y panel's drones with distinct dash types and decreasing widths, so
# curves that coincide (the baseline's y errors) stay visible, and prints $AXES_YNOTE there.
axes() {
  local csv=$1 off=$2 name=$3 unit=$4 style=${5:-} a d axis lw dt
  for a in 0 1 2; do
    axis=$(echo x y z | cut -d' ' -f$((a + 1)))
    echo "set ylabel '${name}_{i,${axis}} (${unit})'"
    [[ $a -eq 2 ]] && echo "set xlabel 'time t (s)'" || echo "unset xlabel"
    [[ $a -eq 0 ]] && echo "set key top right" || echo "unset key"
    if [[ "$style" == distinct && $a -eq 1 ]]; then
      echo "set key bottom right"
      echo "set label 9 '${AXES_YNOTE:-}' at graph 0.98, graph 0.55 right front"
    fi
    # AXES_MARK="AXIS T VALUE TEXT": a marked point with a label in that axis's panel
    if [[ -n "${AXES_MARK:-}" && "${AXES_MARK%% *}" == "$axis" ]]; then
      local mt mv mtext
      read -r _ mt mv mtext <<< "$AXES_MARK"
      echo "set object 8 circle at $mt, $mv size graph 0.012 fillcolor rgb '#000000' fillstyle empty border lw 2 front"
      echo "set label 8 '$mtext' at $mt, $mv offset 2,-1.6 front"
    fi
    echo -n "plot "
    for d in 0 1 2 3; do
      lw=1.5 dt=1
      if [[ "$style" == distinct && $a -eq 1 ]]; then lw=$(echo "6 4 2.4 1" | cut -d' ' -f$((d + 1))); dt=$((d + 1)); fi
      echo -n "'$csv' skip 1 using 1:$((2 + 18 * d + off + a)) with lines lw $lw dt $dt lc $((d + 1)) title 'drone $((d + 1))'"
      [[ $d -lt 3 ]] && echo -n ", "
    done
    echo
    echo "unset label 9; unset label 8; unset object 8"
  done
}

# gnuplot expression of ||e_i||_inf for drone index d (0-based) in a plot's using clause
enorm() {
  local b=$((2 + 18 * $1 + 9))
  echo "(abs(column($b)) > abs(column($((b + 1)))) ? (abs(column($b)) > abs(column($((b + 2)))) ? abs(column($b)) : abs(column($((b + 2))))) : (abs(column($((b + 1)))) > abs(column($((b + 2)))) ? abs(column($((b + 1)))) : abs(column($((b + 2))))))"
}

# formation_data CSV PREFIX TIMES...: for every time, the ring of drones in id order (closed)
# -> PREFIX-rings.dat, the spokes drone-target -> PREFIX-spokes.dat (every segment its own data
# set: two blank lines, so splot draws no mesh between them), the target's positions with a
# label "t = ... s" -> PREFIX-labels.dat.
formation_data() {
  local csv=$1 prefix=$2
  shift 2
  awk -F, -v OFS=, -v times="$*" -v prefix="$prefix" 'BEGIN { nt = split(times, T, " ") }
    NR > 1 { for (k = 1; k <= nt; k++) if (($1 - T[k]) < 1e-9 && (T[k] - $1) < 1e-9) row[k] = $0 }
    END {
      rings = prefix "-rings.dat"; spokes = prefix "-spokes.dat"; labels = prefix "-labels.dat"
      printf "" > rings; printf "" > spokes; printf "" > labels
      for (k = 1; k <= nt; k++) { split(row[k], f, ",")
        for (d = 0; d <= 4; d++) { b = 2 + 18 * (d % 4); print f[b], f[b + 1], f[b + 2] > rings }
        print "\n" > rings
        for (d = 0; d < 4; d++) { b = 2 + 18 * d; print f[74], f[75], f[76] > spokes; print f[b], f[b + 1], f[b + 2] > spokes; print "\n" > spokes }
        printf "%s,%s,%s,t = %g s\n", f[74], f[75], f[76], T[k] > labels } }' "$csv"
}

# ranges CSV...: "xlo xhi ylo yhi zlo zhi" over every drone and the target of all CSVs,
# widened to multiples of 50 m (the same ranges for Figs. 4 and 11).
ranges() {
  awk -F, 'FNR == 1 { next }
    { for (d = 0; d <= 4; d++) { b = (d < 4) ? 2 + 18 * d : 74
        for (a = 0; a < 3; a++) { v = $(b + a); if (!(a in lo) || v < lo[a]) lo[a] = v; if (!(a in hi) || v > hi[a]) hi[a] = v } } }
    function fl(v) { return 50 * int((v >= 0 ? v : v - 49.999999) / 50) }
    function cl(v) { return -fl(-v) }
    END { printf "%d %d %d %d %d %d\n", fl(lo[0]) - 50, cl(hi[0]) + 50, fl(lo[1]), cl(hi[1]) + 50, fl(lo[2]) - 50, cl(hi[2]) + 50 }' "$@"
}

# trajectories CSV OUT.png TITLE RANGES: Figs. 4 and 11, the 3-D trajectories, the formation at
# t = 20, 40, 60 s (drones joined in id order and to the target), start points, the target's
# start; RANGES from ranges(), tick marks start one step inside each range (no corner clash).
trajectories() {
  local csv=$1 png=$2 title=$3 dat="${2%.png}-formation"
  local xlo xhi ylo yhi zlo zhi
  read -r xlo xhi ylo yhi zlo zhi <<< "$4"
  formation_data "$csv" "$dat" 20 40 60
  cat <<EOF
reset
set datafile separator ','
set terminal pngcairo size 1200,900 font 'DejaVu Sans,11'
set output '$png'
set title '$title'
set xlabel 'x (m)' offset 0,-1
set ylabel 'y (m)' offset 0,-1
set zlabel 'z (m)' rotate parallel offset -1,0
set xrange [$xlo:$xhi]; set yrange [$ylo:$yhi]; set zrange [$zlo:$zhi]
set xtics $((xlo + 100)), 100, $((xhi - 50)) offset 0,-0.3
set ytics $((ylo + 100)), 100, $((yhi - 50)) offset 0.5,-0.3
set ztics $((zlo + 50)), 100, $((zhi))
set view 58, 32, 1.05, 1.15
set ticslevel 0
set grid
set key at screen 0.995, screen 0.94 right top box opaque spacing 1.15 width 1 font ',10'
splot for [d=0:3] '$csv' skip 1 using (column(2+18*d)):(column(3+18*d)):(column(4+18*d)) with lines lw 1.6 lc d+1 title sprintf('drone %d', d+1), \
      '$csv' skip 1 using 74:75:76 with lines lw 4 lc rgb 'black' title 'target r_0 (along y, 10 m/s)', \
      for [d=0:3] '$csv' every ::0::0 skip 1 using (column(2+18*d)):(column(3+18*d)):(column(4+18*d)) with points pt 7 ps 1.6 lc d+1 notitle, \
      NaN with points pt 7 ps 1.6 lc rgb 'gray40' title 'drones at t = 0', \
      '$csv' every ::0::0 skip 1 using 74:75:76 with points pt 3 ps 3 lw 3 lc rgb 'black' title 'target at t = 0', \
      '$dat-rings.dat' using 1:2:3 with lines lw 3 lc rgb '#cc0000' title 'formation at t = 20, 40, 60 s (drones 1-2-3-4-1)', \
      '$dat-spokes.dat' using 1:2:3 with lines lw 1.5 dt 2 lc rgb '#cc0000' title 'drone - target at t = 20, 40, 60 s', \
      '$dat-labels.dat' using 1:2:3 with points pt 5 ps 1.3 lc rgb 'black' notitle, \
      '$dat-labels.dat' using 1:2:(\$3 - 150):4 with labels font ',10:Bold' tc rgb '#cc0000' notitle
EOF
}
