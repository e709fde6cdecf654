# batchirl report: Figure 4.5.1 (normalised return vs demonstration episodes)
# MountainCar-v0 / tril+dsfn@all-iterations: n normalized_mean normalized_se
$d_0_0 << EOD
1 0.7446325206273856 0.019657323633616948
EOD
# MountainCar-v0 / tril+dsfn@no-constraint: n normalized_mean normalized_se
$d_0_1 << EOD
1 0 0
EOD
# MountainCar-v0 / tril+dsfn@noise: n normalized_mean normalized_se
$d_0_2 << EOD
1 0.7363892782651701 0.019535125908705757
EOD
# MountainCar-v0 / tril+dsfn@pi0-bc: n normalized_mean normalized_se
$d_0_3 << EOD
1 0.7363892782651701 0.019535125908705757
EOD
# MountainCar-v0 / tril+dsfn@pi0-uniform: n normalized_mean normalized_se
$d_0_4 << EOD
1 0.7320383749340585 0.013539898300516847
EOD
# MountainCar-v0 / tril+dsfn@thesis: n normalized_mean normalized_se
$d_0_5 << EOD
1 0.7379413136799142 0.016997812534360075
EOD
# MountainCar-v0 / tril+dsfn@uniform-model: n normalized_mean normalized_se
$d_0_6 << EOD
1 0.7363892782651701 0.019535125908705757
EOD
# MountainCar-v0 / tril+dsfn@uniform-off-policy: n normalized_mean normalized_se
$d_0_7 << EOD
1 0.7387089154629483 0.015119545820661941
EOD
set terminal pngcairo size 860,500 enhanced font 'DejaVu Sans,11'
set output 'figure.png'
set multiplot layout 1,1 title 'Normalised return vs demonstration episodes (mean ± 1 s.e. over seeds)' font ',15'
set logscale x 10
set grid xtics ytics lc rgb '#dddddd'
set border 3
set tics nomirror
set xlabel 'demonstration episodes'
set ylabel 'normalised return'
set xtics ('1' 1)
set mxtics 10
set xrange [0.5555555555555556:1.8]
set yrange [-0.08:1.08]
set title 'MountainCar-v0' font ',13'
set key center right box opaque font ',10' spacing 1.1
plot 1 with lines dt 2 lc rgb '#888888' title 'expert', 0 with lines dt 3 lc rgb '#888888' title 'random policy', \
  $d_0_0 using ($1*0.8770580193070292):2:3 with yerrorlines lw 2 pt 7 ps 1.1 lc rgb '#0072B2' title 'tril+dsfn@all-iterations', \
  $d_0_1 using ($1*0.9105545012387506):2:3 with yerrorlines lw 2 pt 5 ps 1.1 lc rgb '#D55E00' title 'tril+dsfn@no-constraint', \
  $d_0_2 using ($1*0.9453302763039966):2:3 with yerrorlines lw 2 pt 9 ps 1.1 lc rgb '#009E73' title 'tril+dsfn@noise', \
  $d_0_3 using ($1*0.9814342030940909):2:3 with yerrorlines lw 2 pt 11 ps 1.1 lc rgb '#CC79A7' title 'tril+dsfn@pi0-bc', \
  $d_0_4 using ($1*1.0189170062011066):2:3 with yerrorlines lw 2 pt 13 ps 1.1 lc rgb '#E69F00' title 'tril+dsfn@pi0-uniform', \
  $d_0_5 using ($1*1.0578313474839167):2:3 with yerrorlines lw 2 pt 15 ps 1.1 lc rgb '#56B4E9' title 'tril+dsfn@thesis', \
  $d_0_6 using ($1*1.098231900056026):2:3 with yerrorlines lw 2 pt 1 ps 1.1 lc rgb '#000000' title 'tril+dsfn@uniform-model', \
  $d_0_7 using ($1*1.140175425099138):2:3 with yerrorlines lw 2 pt 2 ps 1.1 lc rgb '#F0E442' title 'tril+dsfn@uniform-off-policy'
unset multiplot
set output
set terminal svg size 860,500 enhanced font 'DejaVu Sans,11' background 'white'
set output 'figure.svg'
set multiplot layout 1,1 title 'Normalised return vs demonstration episodes (mean ± 1 s.e. over seeds)' font ',15'
set logscale x 10
set grid xtics ytics lc rgb '#dddddd'
set border 3
set tics nomirror
set xlabel 'demonstration episodes'
set ylabel 'normalised return'
set xtics ('1' 1)
set mxtics 10
set xrange [0.5555555555555556:1.8]
set yrange [-0.08:1.08]
set title 'MountainCar-v0' font ',13'
set key center right box opaque font ',10' spacing 1.1
plot 1 with lines dt 2 lc rgb '#888888' title 'expert', 0 with lines dt 3 lc rgb '#888888' title 'random policy', \
  $d_0_0 using ($1*0.8770580193070292):2:3 with yerrorlines lw 2 pt 7 ps 1.1 lc rgb '#0072B2' title 'tril+dsfn@all-iterations', \
  $d_0_1 using ($1*0.9105545012387506):2:3 with yerrorlines lw 2 pt 5 ps 1.1 lc rgb '#D55E00' title 'tril+dsfn@no-constraint', \
  $d_0_2 using ($1*0.9453302763039966):2:3 with yerrorlines lw 2 pt 9 ps 1.1 lc rgb '#009E73' title 'tril+dsfn@noise', \
  $d_0_3 using ($1*0.9814342030940909):2:3 with yerrorlines lw 2 pt 11 ps 1.1 lc rgb '#CC79A7' title 'tril+dsfn@pi0-bc', \
  $d_0_4 using ($1*1.0189170062011066):2:3 with yerrorlines lw 2 pt 13 ps 1.1 lc rgb '#E69F00' title 'tril+dsfn@pi0-uniform', \
  $d_0_5 using ($1*1.0578313474839167):2:3 with yerrorlines lw 2 pt 15 ps 1.1 lc rgb '#56B4E9' title 'tril+dsfn@thesis', \
  $d_0_6 using ($1*1.098231900056026):2:3 with yerrorlines lw 2 pt 1 ps 1.1 lc rgb '#000000' title 'tril+dsfn@uniform-model', \
  $d_0_7 using ($1*1.140175425099138):2:3 with yerrorlines lw 2 pt 2 ps 1.1 lc rgb '#F0E442' title 'tril+dsfn@uniform-off-policy'
unset multiplot
set output
