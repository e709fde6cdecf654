# batchirl reward-figure: Figure 4.5.2 (learned reward vs standardised vitals)
# heart rate / no vasopressor: z reward states
$d_0_0 << EOD
-1.7602517851412194 0.762917626078094 2396
0.270397612984095 0.3939966204192878 9011
2.301047011109409 0.9082847568520259 774
EOD
# heart rate / vasopressor: z reward states
$d_0_1 << EOD
-1.7602517851412194 0.7691901630355965 2396
0.270397612984095 0.4002691573767374 9011
2.301047011109409 0.9145572938095066 774
EOD
# systolic BP / no vasopressor: z reward states
$d_1_0 << EOD
-2.529516425268828 1.148654646227256 452
-0.35904308234127136 0.28572702783770987 9262
1.811430260586285 1.1818690508946896 2467
EOD
# systolic BP / vasopressor: z reward states
$d_1_1 << EOD
-2.529516425268828 1.1549271831847352 452
-0.35904308234127136 0.2919995647951694 9262
1.811430260586285 1.1881415878521757 2467
EOD
# glucose / no vasopressor: z reward states
$d_2_0 << EOD
-1.7071863044376678 -0.1052332183384941 1491
-0.9074617967133579 -0.026735261904375328 2147
-0.10773728898904801 1.14306109484904 3966
0.6919872187352619 0.26293306259460925 2384
1.4917117264595718 0.5177187382304412 2193
EOD
# glucose / vasopressor: z reward states
$d_2_1 << EOD
-1.7071863044376678 -0.09896068138101978 1491
-0.9074617967133579 -0.02046272494689967 2147
-0.10773728898904801 1.1493336318065175 3966
0.6919872187352619 0.26920559955207884 2384
1.4917117264595718 0.5239912751878986 2193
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
