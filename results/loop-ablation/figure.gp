# batchirl report: Figure 4.5.1 (normalised return vs demonstration episodes)
# MountainCar-v0 / tril+dsfn@all-iterations: n normalized_mean normalized_se
$d_0_0 << EOD
1 0.7446325206273856 0.019657323633616948
10 0.9912793783378726 0.0042749971305921
EOD
# MountainCar-v0 / tril+dsfn@no-constraint: n normalized_mean normalized_se
$d_0_1 << EOD
1 0 0
10 0.4359221188838357 0.12338292287278463
EOD
# MountainCar-v0 / tril+dsfn@noise: n normalized_mean normalized_se
$d_0_2 << EOD
1 0.7363892782651701 0.019535125908705757
10 0.9909903742411441 0.004260956124431475
EOD
# MountainCar-v0 / tril+dsfn@pi0-bc: n normalized_mean normalized_se
$d_0_3 << EOD
1 0.7363892782651701 0.019535125908705757
10 0.9909903742411441 0.004260956124431475
EOD
# MountainCar-v0 / tril+dsfn@pi0-uniform: n normalized_mean normalized_se
$d_0_4 << EOD
1 0.7320383749340585 0.013539898300516847
10 0.9970941195032538 0.00273711407664606
EOD
# MountainCar-v0 / tril+dsfn@thesis: n normalized_mean normalized_se
$d_0_5 << EOD
1 0.7379413136799142 0.016997812534360075
10 0.9988109233545448 0.0016761033632938813
EOD
# MountainCar-v0 / tril+dsfn@uniform-model: n normalized_mean normalized_se
$d_0_6 << EOD
1 0.7363892782651701 0.019535125908705757
10 0.9909903742411441 0.004260956124431475
EOD
# MountainCar-v0 / tril+dsfn@uniform-off-policy: n normalized_mean normalized_se
$d_0_7 << EOD
1 0.7387089154629483 0.015119545820661941
10 0.9970559490651503 0.002858553927584933
EOD
# Acrobot-v1 / tril+dsfn@all-iterations: n normalized_mean normalized_se
$d_1_0 << EOD
1 0.9899710219313679 0.011743104504947017
10 1.0022417577893337 0.0011470922741984545
EOD
# Acrobot-v1 / tril+dsfn@no-constraint: n normalized_mean normalized_se
$d_1_1 << EOD
1 0.790976766618403 0.1978571810731813
10 0.5917745714331197 0.1835019187779869
EOD
# Acrobot-v1 / tril+dsfn@noise: n normalized_mean normalized_se
$d_1_2 << EOD
1 0.992059839989891 0.013221483634731256
10 1.0003345400190125 0.0064978669796630925
EOD
# Acrobot-v1 / tril+dsfn@pi0-bc: n normalized_mean normalized_se
$d_1_3 << EOD
1 0.992059839989891 0.013221483634731256
10 1.0004476872333772 0.006406486700903932
EOD
# Acrobot-v1 / tril+dsfn@pi0-uniform: n normalized_mean normalized_se
$d_1_4 << EOD
1 0.9933147810560972 0.0052246669215718
10 0.9981234608896589 0.005404369138018668
EOD
# Acrobot-v1 / tril+dsfn@thesis: n normalized_mean normalized_se
$d_1_5 << EOD
1 0.9939241187854666 0.012089249783085565
10 1.0012148507991907 0.003364666004633138
EOD
# Acrobot-v1 / tril+dsfn@uniform-model: n normalized_mean normalized_se
$d_1_6 << EOD
1 0.992059839989891 0.013221483634731256
10 1.0003345400190125 0.0064978669796630925
EOD
# Acrobot-v1 / tril+dsfn@uniform-off-policy: n normalized_mean normalized_se
$d_1_7 << EOD
1 0.9963504870877365 0.007983179164894104
10 1.000154093612697 0.004398582257265096
EOD
# CartPole-v0 / tril+dsfn@all-iterations: n normalized_mean normalized_se
$d_2_0 << EOD
1 1 0
10 1 0
EOD
# CartPole-v0 / tril+dsfn@no-constraint: n normalized_mean normalized_se
$d_2_1 << EOD
1 0.9484582168637143 0.04982851233211745
10 0.5797080724775772 0.21861067987940408
EOD
# CartPole-v0 / tril+dsfn@noise: n normalized_mean normalized_se
$d_2_2 << EOD
1 1 0
10 1 0
EOD
# CartPole-v0 / tril+dsfn@pi0-bc: n normalized_mean normalized_se
$d_2_3 << EOD
1 1 0
10 1 0
EOD
# CartPole-v0 / tril+dsfn@pi0-uniform: n normalized_mean normalized_se
$d_2_4 << EOD
1 1 0
10 1 0
EOD
# CartPole-v0 / tril+dsfn@thesis: n normalized_mean normalized_se
$d_2_5 << EOD
1 1 0
10 1 0
EOD
# CartPole-v0 / tril+dsfn@uniform-model: n normalized_mean normalized_se
$d_2_6 << EOD
1 1 0
10 1 0
EOD
# CartPole-v0 / tril+dsfn@uniform-off-policy: n normalized_mean normalized_se
$d_2_7 << EOD
1 1 0
10 1 0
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
set xtics ('1' 1, '10' 10)
set mxtics 10
set xrange [0.5555555555555556:18]
set yrange [-0.08054833391474249:1.0874025078490237]
set title 'MountainCar-v0' font ',13'
unset key
plot 1 with lines dt 2 lc rgb '#888888' title 'expert', 0 with lines dt 3 lc rgb '#888888' title 'random policy', \
  $d_0_0 using ($1*0.8770580193070292):2:3 with yerrorlines lw 2 pt 7 ps 1.1 lc rgb '#0072B2' title 'tril+dsfn@all-iterations' noenhanced, \
  $d_0_1 using ($1*0.9105545012387506):2:3 with yerrorlines lw 2 pt 5 ps 1.1 lc rgb '#D55E00' title 'tril+dsfn@no-constraint' noenhanced, \
  $d_0_2 using ($1*0.9453302763039966):2:3 with yerrorlines lw 2 pt 9 ps 1.1 lc rgb '#009E73' title 'tril+dsfn@noise' noenhanced, \
  $d_0_3 using ($1*0.9814342030940909):2:3 with yerrorlines lw 2 pt 11 ps 1.1 lc rgb '#CC79A7' title 'tril+dsfn@pi0-bc' noenhanced, \
  $d_0_4 using ($1*1.0189170062011066):2:3 with yerrorlines lw 2 pt 13 ps 1.1 lc rgb '#E69F00' title 'tril+dsfn@pi0-uniform' noenhanced, \
  $d_0_5 using ($1*1.0578313474839167):2:3 with yerrorlines lw 2 pt 15 ps 1.1 lc rgb '#56B4E9' title 'tril+dsfn@thesis' noenhanced, \
  $d_0_6 using ($1*1.098231900056026):2:3 with yerrorlines lw 2 pt 1 ps 1.1 lc rgb '#000000' title 'tril+dsfn@uniform-model' noenhanced, \
  $d_0_7 using ($1*1.140175425099138):2:3 with yerrorlines lw 2 pt 2 ps 1.1 lc rgb '#F0E442' title 'tril+dsfn@uniform-off-policy' noenhanced
set title 'Acrobot-v1' font ',13'
set key center right box opaque font ',10' spacing 1.1
plot 1 with lines dt 2 lc rgb '#888888' title 'expert', 0 with lines dt 3 lc rgb '#888888' title 'random policy', \
  $d_1_0 using ($1*0.8770580193070292):2:3 with yerrorlines lw 2 pt 7 ps 1.1 lc rgb '#0072B2' title 'tril+dsfn@all-iterations' noenhanced, \
  $d_1_1 using ($1*0.9105545012387506):2:3 with yerrorlines lw 2 pt 5 ps 1.1 lc rgb '#D55E00' title 'tril+dsfn@no-constraint' noenhanced, \
  $d_1_2 using ($1*0.9453302763039966):2:3 with yerrorlines lw 2 pt 9 ps 1.1 lc rgb '#009E73' title 'tril+dsfn@noise' noenhanced, \
  $d_1_3 using ($1*0.9814342030940909):2:3 with yerrorlines lw 2 pt 11 ps 1.1 lc rgb '#CC79A7' title 'tril+dsfn@pi0-bc' noenhanced, \
  $d_1_4 using ($1*1.0189170062011066):2:3 with yerrorlines lw 2 pt 13 ps 1.1 lc rgb '#E69F00' title 'tril+dsfn@pi0-uniform' noenhanced, \
  $d_1_5 using ($1*1.0578313474839167):2:3 with yerrorlines lw 2 pt 15 ps 1.1 lc rgb '#56B4E9' title 'tril+dsfn@thesis' noenhanced, \
  $d_1_6 using ($1*1.098231900056026):2:3 with yerrorlines lw 2 pt 1 ps 1.1 lc rgb '#000000' title 'tril+dsfn@uniform-model' noenhanced, \
  $d_1_7 using ($1*1.140175425099138):2:3 with yerrorlines lw 2 pt 2 ps 1.1 lc rgb '#F0E442' title 'tril+dsfn@uniform-off-policy' noenhanced
set title 'CartPole-v0' font ',13'
unset key
plot 1 with lines dt 2 lc rgb '#888888' title 'expert', 0 with lines dt 3 lc rgb '#888888' title 'random policy', \
  $d_2_0 using ($1*0.8770580193070292):2:3 with yerrorlines lw 2 pt 7 ps 1.1 lc rgb '#0072B2' title 'tril+dsfn@all-iterations' noenhanced, \
  $d_2_1 using ($1*0.9105545012387506):2:3 with yerrorlines lw 2 pt 5 ps 1.1 lc rgb '#D55E00' title 'tril+dsfn@no-constraint' noenhanced, \
  $d_2_2 using ($1*0.9453302763039966):2:3 with yerrorlines lw 2 pt 9 ps 1.1 lc rgb '#009E73' title 'tril+dsfn@noise' noenhanced, \
  $d_2_3 using ($1*0.9814342030940909):2:3 with yerrorlines lw 2 pt 11 ps 1.1 lc rgb '#CC79A7' title 'tril+dsfn@pi0-bc' noenhanced, \
  $d_2_4 using ($1*1.0189170062011066):2:3 with yerrorlines lw 2 pt 13 ps 1.1 lc rgb '#E69F00' title 'tril+dsfn@pi0-uniform' noenhanced, \
  $d_2_5 using ($1*1.0578313474839167):2:3 with yerrorlines lw 2 pt 15 ps 1.1 lc rgb '#56B4E9' title 'tril+dsfn@thesis' noenhanced, \
  $d_2_6 using ($1*1.098231900056026):2:3 with yerrorlines lw 2 pt 1 ps 1.1 lc rgb '#000000' title 'tril+dsfn@uniform-model' noenhanced, \
  $d_2_7 using ($1*1.140175425099138):2:3 with yerrorlines lw 2 pt 2 ps 1.1 lc rgb '#F0E442' title 'tril+dsfn@uniform-off-policy' noenhanced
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
set xtics ('1' 1, '10' 10)
set mxtics 10
set xrange [0.5555555555555556:18]
set yrange [-0.08054833391474249:1.0874025078490237]
set title 'MountainCar-v0' font ',13'
unset key
plot 1 with lines dt 2 lc rgb '#888888' title 'expert', 0 with lines dt 3 lc rgb '#888888' title 'random policy', \
  $d_0_0 using ($1*0.8770580193070292):2:3 with yerrorlines lw 2 pt 7 ps 1.1 lc rgb '#0072B2' title 'tril+dsfn@all-iterations' noenhanced, \
  $d_0_1 using ($1*0.9105545012387506):2:3 with yerrorlines lw 2 pt 5 ps 1.1 lc rgb '#D55E00' title 'tril+dsfn@no-constraint' noenhanced, \
  $d_0_2 using ($1*0.9453302763039966):2:3 with yerrorlines lw 2 pt 9 ps 1.1 lc rgb '#009E73' title 'tril+dsfn@noise' noenhanced, \
  $d_0_3 using ($1*0.9814342030940909):2:3 with yerrorlines lw 2 pt 11 ps 1.1 lc rgb '#CC79A7' title 'tril+dsfn@pi0-bc' noenhanced, \
  $d_0_4 using ($1*1.0189170062011066):2:3 with yerrorlines lw 2 pt 13 ps 1.1 lc rgb '#E69F00' title 'tril+dsfn@pi0-uniform' noenhanced, \
  $d_0_5 using ($1*1.0578313474839167):2:3 with yerrorlines lw 2 pt 15 ps 1.1 lc rgb '#56B4E9' title 'tril+dsfn@thesis' noenhanced, \
  $d_0_6 using ($1*1.098231900056026):2:3 with yerrorlines lw 2 pt 1 ps 1.1 lc rgb '#000000' title 'tril+dsfn@uniform-model' noenhanced, \
  $d_0_7 using ($1*1.140175425099138):2:3 with yerrorlines lw 2 pt 2 ps 1.1 lc rgb '#F0E442' title 'tril+dsfn@uniform-off-policy' noenhanced
set title 'Acrobot-v1' font ',13'
set key center right box opaque font ',10' spacing 1.1
plot 1 with lines dt 2 lc rgb '#888888' title 'expert', 0 with lines dt 3 lc rgb '#888888' title 'random policy', \
  $d_1_0 using ($1*0.8770580193070292):2:3 with yerrorlines lw 2 pt 7 ps 1.1 lc rgb '#0072B2' title 'tril+dsfn@all-iterations' noenhanced, \
  $d_1_1 using ($1*0.9105545012387506):2:3 with yerrorlines lw 2 pt 5 ps 1.1 lc rgb '#D55E00' title 'tril+dsfn@no-constraint' noenhanced, \
  $d_1_2 using ($1*0.9453302763039966):2:3 with yerrorlines lw 2 pt 9 ps 1.1 lc rgb '#009E73' title 'tril+dsfn@noise' noenhanced, \
  $d_1_3 using ($1*0.9814342030940909):2:3 with yerrorlines lw 2 pt 11 ps 1.1 lc rgb '#CC79A7' title 'tril+dsfn@pi0-bc' noenhanced, \
  $d_1_4 using ($1*1.0189170062011066):2:3 with yerrorlines lw 2 pt 13 ps 1.1 lc rgb '#E69F00' title 'tril+dsfn@pi0-uniform' noenhanced, \
  $d_1_5 using ($1*1.0578313474839167):2:3 with yerrorlines lw 2 pt 15 ps 1.1 lc rgb '#56B4E9' title 'tril+dsfn@thesis' noenhanced, \
  $d_1_6 using ($1*1.098231900056026):2:3 with yerrorlines lw 2 pt 1 ps 1.1 lc rgb '#000000' title 'tril+dsfn@uniform-model' noenhanced, \
  $d_1_7 using ($1*1.140175425099138):2:3 with yerrorlines lw 2 pt 2 ps 1.1 lc rgb '#F0E442' title 'tril+dsfn@uniform-off-policy' noenhanced
set title 'CartPole-v0' font ',13'
unset key
plot 1 with lines dt 2 lc rgb '#888888' title 'expert', 0 with lines dt 3 lc rgb '#888888' title 'random policy', \
  $d_2_0 using ($1*0.8770580193070292):2:3 with yerrorlines lw 2 pt 7 ps 1.1 lc rgb '#0072B2' title 'tril+dsfn@all-iterations' noenhanced, \
  $d_2_1 using ($1*0.9105545012387506):2:3 with yerrorlines lw 2 pt 5 ps 1.1 lc rgb '#D55E00' title 'tril+dsfn@no-constraint' noenhanced, \
  $d_2_2 using ($1*0.9453302763039966):2:3 with yerrorlines lw 2 pt 9 ps 1.1 lc rgb '#009E73' title 'tril+dsfn@noise' noenhanced, \
  $d_2_3 using ($1*0.9814342030940909):2:3 with yerrorlines lw 2 pt 11 ps 1.1 lc rgb '#CC79A7' title 'tril+dsfn@pi0-bc' noenhanced, \
  $d_2_4 using ($1*1.0189170062011066):2:3 with yerrorlines lw 2 pt 13 ps 1.1 lc rgb '#E69F00' title 'tril+dsfn@pi0-uniform' noenhanced, \
  $d_2_5 using ($1*1.0578313474839167):2:3 with yerrorlines lw 2 pt 15 ps 1.1 lc rgb '#56B4E9' title 'tril+dsfn@thesis' noenhanced, \
  $d_2_6 using ($1*1.098231900056026):2:3 with yerrorlines lw 2 pt 1 ps 1.1 lc rgb '#000000' title 'tril+dsfn@uniform-model' noenhanced, \
  $d_2_7 using ($1*1.140175425099138):2:3 with yerrorlines lw 2 pt 2 ps 1.1 lc rgb '#F0E442' title 'tril+dsfn@uniform-off-policy' noenhanced
unset multiplot
set output
