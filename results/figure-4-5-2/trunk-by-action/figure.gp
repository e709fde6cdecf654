# batchirl reward-figure: Figure 4.5.2 (learned reward vs standardised vitals)
# heart rate / no vasopressor: z reward states
$d_0_0 << EOD
-1.7602517851412194 -0.0893851314102625 2396
0.270397612984095 0.08717204967925365 9011
2.301047011109409 0.18862273307702568 774
EOD
# heart rate / vasopressor: z reward states
$d_0_1 << EOD
-1.7602517851412194 0.16592776406884785 2396
0.270397612984095 -0.04912826951645003 9011
2.301047011109409 -0.12775218383782744 774
EOD
# systolic BP / no vasopressor: z reward states
$d_1_0 << EOD
-2.529516425268828 0.10454234902895128 452
-0.35904308234127136 0.06770233773000828 9262
1.811430260586285 0.017439143245221177 2467
EOD
# systolic BP / vasopressor: z reward states
$d_1_1 << EOD
-2.529516425268828 0.01091752373606604 452
-0.35904308234127136 -0.03274992084362873 9262
1.811430260586285 0.06257922250941839 2467
EOD
# glucose / no vasopressor: z reward states
$d_2_0 << EOD
-1.7071863044376678 -0.05070141737677043 1491
-0.9074617967133579 -0.02245710180653656 2147
-0.10773728898904801 0.03507937254944055 3966
0.6919872187352619 0.1375391024426737 2384
1.4917117264595718 0.17060089344977106 2193
EOD
# glucose / vasopressor: z reward states
$d_2_1 << EOD
-1.7071863044376678 0.02998633164249606 1491
-0.9074617967133579 0.009845166679285955 2147
-0.10773728898904801 0.05696620167657665 3966
0.6919872187352619 -0.08843152792756204 2384
1.4917117264595718 -0.10258389913526336 2193
EOD
set terminal pngcairo size 1320,420 enhanced font 'DejaVu Sans,11'
set output 'figure.png'
set multiplot layout 1,3 title 'Learned reward (tril+dsfn, Sepsis-Sim-v2) vs standardised vitals' font ',14'
set grid xtics ytics lc rgb '#dddddd'
set border 3
set tics nomirror
set ylabel 'learned reward w^T{/Symbol f}(s,a)'
set key top left font ',10'
set title 'heart rate' font ',12'
set xlabel 'standardised heart rate (z)'
set key
plot $d_0_0 using 1:2 with linespoints lw 2 dt 2 pt 7 lc rgb '#0072B2' title 'no vasopressor', \
  $d_0_1 using 1:2 with linespoints lw 2 dt 1 pt 7 lc rgb '#D55E00' title 'vasopressor'
set title 'systolic BP' font ',12'
set xlabel 'standardised systolic BP (z)'
unset key
plot $d_1_0 using 1:2 with linespoints lw 2 dt 2 pt 7 lc rgb '#0072B2' title 'no vasopressor', \
  $d_1_1 using 1:2 with linespoints lw 2 dt 1 pt 7 lc rgb '#D55E00' title 'vasopressor'
set title 'glucose' font ',12'
set xlabel 'standardised glucose (z)'
unset key
plot $d_2_0 using 1:2 with linespoints lw 2 dt 2 pt 7 lc rgb '#0072B2' title 'no vasopressor', \
  $d_2_1 using 1:2 with linespoints lw 2 dt 1 pt 7 lc rgb '#D55E00' title 'vasopressor'
unset multiplot
set output
set terminal svg size 1320,420 enhanced font 'DejaVu Sans,11' background 'white'
set output 'figure.svg'
set multiplot layout 1,3 title 'Learned reward (tril+dsfn, Sepsis-Sim-v2) vs standardised vitals' font ',14'
set grid xtics ytics lc rgb '#dddddd'
set border 3
set tics nomirror
set ylabel 'learned reward w^T{/Symbol f}(s,a)'
set key top left font ',10'
set title 'heart rate' font ',12'
set xlabel 'standardised heart rate (z)'
set key
plot $d_0_0 using 1:2 with linespoints lw 2 dt 2 pt 7 lc rgb '#0072B2' title 'no vasopressor', \
  $d_0_1 using 1:2 with linespoints lw 2 dt 1 pt 7 lc rgb '#D55E00' title 'vasopressor'
set title 'systolic BP' font ',12'
set xlabel 'standardised systolic BP (z)'
unset key
plot $d_1_0 using 1:2 with linespoints lw 2 dt 2 pt 7 lc rgb '#0072B2' title 'no vasopressor', \
  $d_1_1 using 1:2 with linespoints lw 2 dt 1 pt 7 lc rgb '#D55E00' title 'vasopressor'
set title 'glucose' font ',12'
set xlabel 'standardised glucose (z)'
unset key
plot $d_2_0 using 1:2 with linespoints lw 2 dt 2 pt 7 lc rgb '#0072B2' title 'no vasopressor', \
  $d_2_1 using 1:2 with linespoints lw 2 dt 1 pt 7 lc rgb '#D55E00' title 'vasopressor'
unset multiplot
set output
