# batchirl report: Figure 4.5.1 (normalised return vs demonstration episodes)
# CartPole-v0 / tril+dsfn: n normalized_mean normalized_se
$d_0_0 << EOD
1 1 0
10 1 0
100 1 0
EOD
# CartPole-v0 / lstd-mu: n normalized_mean normalized_se
$d_0_1 << EOD
1 1 0
10 1 0
100 1 0
EOD
# CartPole-v0 / scirl: n normalized_mean normalized_se
$d_0_2 << EOD
1 0.4070096737905963 0.2626415633737246
10 0.4478158016938605 0.2658867393746264
100 0.24359479395100922 0.266044306661275
EOD
# MountainCar-v0 / tril+dsfn: n normalized_mean normalized_se
$d_1_0 << EOD
1 0.7558029319948946 0.02815621473495808
10 0.9935904299607609 0.004465491145150663
100 0.9964225108283493 0.002283608428915798
EOD
# MountainCar-v0 / lstd-mu: n normalized_mean normalized_se
$d_1_1 << EOD
1 0.7513289189463891 0.021607782650020883
10 0.9302000097028147 0.05314666271733757
100 0.9993019370066506 0.0010642972473619014
EOD
# MountainCar-v0 / scirl: n normalized_mean normalized_se
$d_1_2 << EOD
1 0 0
10 0 0
100 0 0
EOD
# Acrobot-v1 / tril+dsfn: n normalized_mean normalized_se
$d_2_0 << EOD
1 0.9833056527097789 0.020847975949295595
10 1.0018531173976049 0.004488161519373105
100 1.0007467324338901 0.0016923273880984269
EOD
# Acrobot-v1 / lstd-mu: n normalized_mean normalized_se
$d_2_1 << EOD
1 0.9969206067687181 0.005047990987855638
10 1.0013769059209516 0.003830688919556777
100 1.0006560194819578 0.003090230275783125
EOD
# Acrobot-v1 / scirl: n normalized_mean normalized_se
$d_2_2 << EOD
1 0.3431231267179358 0.21482883673678357
10 -0.00036046344182391696 0.0023738010499122376
100 0.09018462716670887 0.04677188343191754
EOD
set terminal pngcairo size 1560,500 enhanced font 'DejaVu Sans,11'
set output 'figure.png'
set multiplot layout 1,3 title 'Normalised return vs demonstration episodes (mean ± 1 s.e. over seeds)' font ',15'
set logscale x 10
set grid xtics ytics lc rgb '#dddddd'
set border 3
set tics nomirror
set xlabel 'demonstration episodes'
set ylabel 'normalised return'
set xtics ('1' 1, '10' 10, '100' 100)
set mxtics 10
set xrange [0.5555555555555556:180]
set yrange [-0.10475277604044526:1.0886445422471573]
set title 'CartPole-v0' font ',13'
unset key
plot 1 with lines dt 2 lc rgb '#888888' title 'expert', 0 with lines dt 3 lc rgb '#888888' title 'random policy', \
  $d_0_0 using ($1*0.8770580193070292):2:3 with yerrorlines lw 2 pt 7 ps 1.1 lc rgb '#0072B2' title 'tril+dsfn', \
  $d_0_1 using ($1*1):2:3 with yerrorlines lw 2 pt 5 ps 1.1 lc rgb '#D55E00' title 'lstd-mu', \
  $d_0_2 using ($1*1.140175425099138):2:3 with yerrorlines lw 2 pt 9 ps 1.1 lc rgb '#009E73' title 'scirl'
set title 'MountainCar-v0' font ',13'
set key center right box opaque font ',10' spacing 1.1
plot 1 with lines dt 2 lc rgb '#888888' title 'expert', 0 with lines dt 3 lc rgb '#888888' title 'random policy', \
  $d_1_0 using ($1*0.8770580193070292):2:3 with yerrorlines lw 2 pt 7 ps 1.1 lc rgb '#0072B2' title 'tril+dsfn', \
  $d_1_1 using ($1*1):2:3 with yerrorlines lw 2 pt 5 ps 1.1 lc rgb '#D55E00' title 'lstd-mu', \
  $d_1_2 using ($1*1.140175425099138):2:3 with yerrorlines lw 2 pt 9 ps 1.1 lc rgb '#009E73' title 'scirl'
set title 'Acrobot-v1' font ',13'
unset key
plot 1 with lines dt 2 lc rgb '#888888' title 'expert', 0 with lines dt 3 lc rgb '#888888' title 'random policy', \
  $d_2_0 using ($1*0.8770580193070292):2:3 with yerrorlines lw 2 pt 7 ps 1.1 lc rgb '#0072B2' title 'tril+dsfn', \
  $d_2_1 using ($1*1):2:3 with yerrorlines lw 2 pt 5 ps 1.1 lc rgb '#D55E00' title 'lstd-mu', \
  $d_2_2 using ($1*1.140175425099138):2:3 with yerrorlines lw 2 pt 9 ps 1.1 lc rgb '#009E73' title 'scirl'
unset multiplot
set output
set terminal svg size 1560,500 enhanced font 'DejaVu Sans,11' background 'white'
set output 'figure.svg'
set multiplot layout 1,3 title 'Normalised return vs demonstration episodes (mean ± 1 s.e. over seeds)' font ',15'
set logscale x 10
set grid xtics ytics lc rgb '#dddddd'
set border 3
set tics nomirror
set xlabel 'demonstration episodes'
set ylabel 'normalised return'
set xtics ('1' 1, '10' 10, '100' 100)
set mxtics 10
set xrange [0.5555555555555556:180]
set yrange [-0.10475277604044526:1.0886445422471573]
set title 'CartPole-v0' font ',13'
unset key
plot 1 with lines dt 2 lc rgb '#888888' title 'expert', 0 with lines dt 3 lc rgb '#888888' title 'random policy', \
  $d_0_0 using ($1*0.8770580193070292):2:3 with yerrorlines lw 2 pt 7 ps 1.1 lc rgb '#0072B2' title 'tril+dsfn', \
  $d_0_1 using ($1*1):2:3 with yerrorlines lw 2 pt 5 ps 1.1 lc rgb '#D55E00' title 'lstd-mu', \
  $d_0_2 using ($1*1.140175425099138):2:3 with yerrorlines lw 2 pt 9 ps 1.1 lc rgb '#009E73' title 'scirl'
set title 'MountainCar-v0' font ',13'
set key center right box opaque font ',10' spacing 1.1
plot 1 with lines dt 2 lc rgb '#888888' title 'expert', 0 with lines dt 3 lc rgb '#888888' title 'random policy', \
  $d_1_0 using ($1*0.8770580193070292):2:3 with yerrorlines lw 2 pt 7 ps 1.1 lc rgb '#0072B2' title 'tril+dsfn', \
  $d_1_1 using ($1*1):2:3 with yerrorlines lw 2 pt 5 ps 1.1 lc rgb '#D55E00' title 'lstd-mu', \
  $d_1_2 using ($1*1.140175425099138):2:3 with yerrorlines lw 2 pt 9 ps 1.1 lc rgb '#009E73' title 'scirl'
set title 'Acrobot-v1' font ',13'
unset key
plot 1 with lines dt 2 lc rgb '#888888' title 'expert', 0 with lines dt 3 lc rgb '#888888' title 'random policy', \
  $d_2_0 using ($1*0.8770580193070292):2:3 with yerrorlines lw 2 pt 7 ps 1.1 lc rgb '#0072B2' title 'tril+dsfn', \
  $d_2_1 using ($1*1):2:3 with yerrorlines lw 2 pt 5 ps 1.1 lc rgb '#D55E00' title 'lstd-mu', \
  $d_2_2 using ($1*1.140175425099138):2:3 with yerrorlines lw 2 pt 9 ps 1.1 lc rgb '#009E73' title 'scirl'
unset multiplot
set output
