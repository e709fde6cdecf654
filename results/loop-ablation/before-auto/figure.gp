# batchirl report: Figure 4.5.1 (normalised return vs demonstration episodes)
# CartPole-v0 / tril+dsfn@all-iterations: n normalized_mean normalized_se
$d_0_0 << EOD
1 1 0
10 1 0
EOD
# CartPole-v0 / tril+dsfn@no-constraint: n normalized_mean normalized_se
$d_0_1 << EOD
1 0.8745842025145176 0.12541579748548237
10 0.8990789336700205 0.08749862132858721
EOD
# CartPole-v0 / tril+dsfn@noise: n normalized_mean normalized_se
$d_0_2 << EOD
1 1 0
10 1 0
EOD
# CartPole-v0 / tril+dsfn@pi0-bc: n normalized_mean normalized_se
$d_0_3 << EOD
1 1 0
10 1 0
EOD
# CartPole-v0 / tril+dsfn@pi0-uniform: n normalized_mean normalized_se
$d_0_4 << EOD
1 1 0
10 1 0
EOD
# CartPole-v0 / tril+dsfn@thesis: n normalized_mean normalized_se
$d_0_5 << EOD
1 1 0
10 1 0
EOD
# CartPole-v0 / tril+dsfn@uniform-model: n normalized_mean normalized_se
$d_0_6 << EOD
1 1 0
10 1 0
EOD
# MountainCar-v0 / tril+dsfn@all-iterations: n normalized_mean normalized_se
$d_1_0 << EOD
1 0.7831563853216821 0.022091667158842754
10 0.9938546462708886 0.0066672743971698525
EOD
# MountainCar-v0 / tril+dsfn@no-constraint: n normalized_mean normalized_se
$d_1_1 << EOD
1 0.34486469864698643 0.34486469864698643
10 0.4149945090265099 0.07007855986701828
EOD
# MountainCar-v0 / tril+dsfn@noise: n normalized_mean normalized_se
$d_1_2 << EOD
1 0.7560947738991142 0.01863541870212893
10 0.9939637562409965 0.0038763470498760825
EOD
# MountainCar-v0 / tril+dsfn@pi0-bc: n normalized_mean normalized_se
$d_1_3 << EOD
1 0.7747265426725248 0.0006388017951161061
10 0.9927214856699715 0.007174130196416828
EOD
# MountainCar-v0 / tril+dsfn@pi0-uniform: n normalized_mean normalized_se
$d_1_4 << EOD
1 0.7882585610824793 0.012684448347615005
10 0.9930289887450023 0.006866627121386137
EOD
# MountainCar-v0 / tril+dsfn@thesis: n normalized_mean normalized_se
$d_1_5 << EOD
1 0.7783013033679397 0.010034079985893783
10 0.9966231155004661 0.004003189301204079
EOD
# MountainCar-v0 / tril+dsfn@uniform-model: n normalized_mean normalized_se
$d_1_6 << EOD
1 0.7558029319948946 0.02815621473495808
10 0.9935904299607609 0.004465491145150663
EOD
# Acrobot-v1 / tril+dsfn@all-iterations: n normalized_mean normalized_se
$d_2_0 << EOD
1 0.9857755706038467 0.019548644807070355
10 1.0092114329698039 0.001347224885788867
EOD
# Acrobot-v1 / tril+dsfn@no-constraint: n normalized_mean normalized_se
$d_2_1 << EOD
1 1.0032362154099879 0.012175035778775323
10 1.0027082284708322 0.00077881095953658
EOD
# Acrobot-v1 / tril+dsfn@noise: n normalized_mean normalized_se
$d_2_2 << EOD
1 0.9924324565098032 0.013252584878729746
10 1.0029053987077148 0.0023911305683924525
EOD
# Acrobot-v1 / tril+dsfn@pi0-bc: n normalized_mean normalized_se
$d_2_3 << EOD
1 0.9855437807344656 0.01960947363114679
10 1.0014372792505173 0.0032690047359245074
EOD
# Acrobot-v1 / tril+dsfn@pi0-uniform: n normalized_mean normalized_se
$d_2_4 << EOD
1 0.9848244264463824 0.02032882791922996
10 1.002766255816637 0.004597981302044252
EOD
# Acrobot-v1 / tril+dsfn@thesis: n normalized_mean normalized_se
$d_2_5 << EOD
1 0.9763256439295924 0.027997228215968673
10 1.0059875961154872 0.0045710617401055744
EOD
# Acrobot-v1 / tril+dsfn@uniform-model: n normalized_mean normalized_se
$d_2_6 << EOD
1 0.9833056527097789 0.020847975949295595
10 1.0018531173976049 0.004488161519373105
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
set yrange [-0.08123290009510106:1.0966441512838643]
set title 'CartPole-v0' font ',13'
unset key
plot 1 with lines dt 2 lc rgb '#888888' title 'expert', 0 with lines dt 3 lc rgb '#888888' title 'random policy', \
  $d_0_0 using ($1*0.8770580193070292):2:3 with yerrorlines lw 2 pt 7 ps 1.1 lc rgb '#0072B2' title 'tril+dsfn@all-iterations', \
  $d_0_1 using ($1*0.9162603270741789):2:3 with yerrorlines lw 2 pt 5 ps 1.1 lc rgb '#D55E00' title 'tril+dsfn@no-constraint', \
  $d_0_2 using ($1*0.9572148803033617):2:3 with yerrorlines lw 2 pt 9 ps 1.1 lc rgb '#009E73' title 'tril+dsfn@noise', \
  $d_0_3 using ($1*1):2:3 with yerrorlines lw 2 pt 11 ps 1.1 lc rgb '#CC79A7' title 'tril+dsfn@pi0-bc', \
  $d_0_4 using ($1*1.0446975079232772):2:3 with yerrorlines lw 2 pt 13 ps 1.1 lc rgb '#E69F00' title 'tril+dsfn@pi0-uniform', \
  $d_0_5 using ($1*1.091392883061106):2:3 with yerrorlines lw 2 pt 15 ps 1.1 lc rgb '#56B4E9' title 'tril+dsfn@thesis', \
  $d_0_6 using ($1*1.140175425099138):2:3 with yerrorlines lw 2 pt 1 ps 1.1 lc rgb '#000000' title 'tril+dsfn@uniform-model'
set title 'MountainCar-v0' font ',13'
set key center right box opaque font ',10' spacing 1.1
plot 1 with lines dt 2 lc rgb '#888888' title 'expert', 0 with lines dt 3 lc rgb '#888888' title 'random policy', \
  $d_1_0 using ($1*0.8770580193070292):2:3 with yerrorlines lw 2 pt 7 ps 1.1 lc rgb '#0072B2' title 'tril+dsfn@all-iterations', \
  $d_1_1 using ($1*0.9162603270741789):2:3 with yerrorlines lw 2 pt 5 ps 1.1 lc rgb '#D55E00' title 'tril+dsfn@no-constraint', \
  $d_1_2 using ($1*0.9572148803033617):2:3 with yerrorlines lw 2 pt 9 ps 1.1 lc rgb '#009E73' title 'tril+dsfn@noise', \
  $d_1_3 using ($1*1):2:3 with yerrorlines lw 2 pt 11 ps 1.1 lc rgb '#CC79A7' title 'tril+dsfn@pi0-bc', \
  $d_1_4 using ($1*1.0446975079232772):2:3 with yerrorlines lw 2 pt 13 ps 1.1 lc rgb '#E69F00' title 'tril+dsfn@pi0-uniform', \
  $d_1_5 using ($1*1.091392883061106):2:3 with yerrorlines lw 2 pt 15 ps 1.1 lc rgb '#56B4E9' title 'tril+dsfn@thesis', \
  $d_1_6 using ($1*1.140175425099138):2:3 with yerrorlines lw 2 pt 1 ps 1.1 lc rgb '#000000' title 'tril+dsfn@uniform-model'
set title 'Acrobot-v1' font ',13'
unset key
plot 1 with lines dt 2 lc rgb '#888888' title 'expert', 0 with lines dt 3 lc rgb '#888888' title 'random policy', \
  $d_2_0 using ($1*0.8770580193070292):2:3 with yerrorlines lw 2 pt 7 ps 1.1 lc rgb '#0072B2' title 'tril+dsfn@all-iterations', \
  $d_2_1 using ($1*0.9162603270741789):2:3 with yerrorlines lw 2 pt 5 ps 1.1 lc rgb '#D55E00' title 'tril+dsfn@no-constraint', \
  $d_2_2 using ($1*0.9572148803033617):2:3 with yerrorlines lw 2 pt 9 ps 1.1 lc rgb '#009E73' title 'tril+dsfn@noise', \
  $d_2_3 using ($1*1):2:3 with yerrorlines lw 2 pt 11 ps 1.1 lc rgb '#CC79A7' title 'tril+dsfn@pi0-bc', \
  $d_2_4 using ($1*1.0446975079232772):2:3 with yerrorlines lw 2 pt 13 ps 1.1 lc rgb '#E69F00' title 'tril+dsfn@pi0-uniform', \
  $d_2_5 using ($1*1.091392883061106):2:3 with yerrorlines lw 2 pt 15 ps 1.1 lc rgb '#56B4E9' title 'tril+dsfn@thesis', \
  $d_2_6 using ($1*1.140175425099138):2:3 with yerrorlines lw 2 pt 1 ps 1.1 lc rgb '#000000' title 'tril+dsfn@uniform-model'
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
set yrange [-0.08123290009510106:1.0966441512838643]
set title 'CartPole-v0' font ',13'
unset key
plot 1 with lines dt 2 lc rgb '#888888' title 'expert', 0 with lines dt 3 lc rgb '#888888' title 'random policy', \
  $d_0_0 using ($1*0.8770580193070292):2:3 with yerrorlines lw 2 pt 7 ps 1.1 lc rgb '#0072B2' title 'tril+dsfn@all-iterations', \
  $d_0_1 using ($1*0.9162603270741789):2:3 with yerrorlines lw 2 pt 5 ps 1.1 lc rgb '#D55E00' title 'tril+dsfn@no-constraint', \
  $d_0_2 using ($1*0.9572148803033617):2:3 with yerrorlines lw 2 pt 9 ps 1.1 lc rgb '#009E73' title 'tril+dsfn@noise', \
  $d_0_3 using ($1*1):2:3 with yerrorlines lw 2 pt 11 ps 1.1 lc rgb '#CC79A7' title 'tril+dsfn@pi0-bc', \
  $d_0_4 using ($1*1.0446975079232772):2:3 with yerrorlines lw 2 pt 13 ps 1.1 lc rgb '#E69F00' title 'tril+dsfn@pi0-uniform', \
  $d_0_5 using ($1*1.091392883061106):2:3 with yerrorlines lw 2 pt 15 ps 1.1 lc rgb '#56B4E9' title 'tril+dsfn@thesis', \
  $d_0_6 using ($1*1.140175425099138):2:3 with yerrorlines lw 2 pt 1 ps 1.1 lc rgb '#000000' title 'tril+dsfn@uniform-model'
set title 'MountainCar-v0' font ',13'
set key center right box opaque font ',10' spacing 1.1
plot 1 with lines dt 2 lc rgb '#888888' title 'expert', 0 with lines dt 3 lc rgb '#888888' title 'random policy', \
  $d_1_0 using ($1*0.8770580193070292):2:3 with yerrorlines lw 2 pt 7 ps 1.1 lc rgb '#0072B2' title 'tril+dsfn@all-iterations', \
  $d_1_1 using ($1*0.9162603270741789):2:3 with yerrorlines lw 2 pt 5 ps 1.1 lc rgb '#D55E00' title 'tril+dsfn@no-constraint', \
  $d_1_2 using ($1*0.9572148803033617):2:3 with yerrorlines lw 2 pt 9 ps 1.1 lc rgb '#009E73' title 'tril+dsfn@noise', \
  $d_1_3 using ($1*1):2:3 with yerrorlines lw 2 pt 11 ps 1.1 lc rgb '#CC79A7' title 'tril+dsfn@pi0-bc', \
  $d_1_4 using ($1*1.0446975079232772):2:3 with yerrorlines lw 2 pt 13 ps 1.1 lc rgb '#E69F00' title 'tril+dsfn@pi0-uniform', \
  $d_1_5 using ($1*1.091392883061106):2:3 with yerrorlines lw 2 pt 15 ps 1.1 lc rgb '#56B4E9' title 'tril+dsfn@thesis', \
  $d_1_6 using ($1*1.140175425099138):2:3 with yerrorlines lw 2 pt 1 ps 1.1 lc rgb '#000000' title 'tril+dsfn@uniform-model'
set title 'Acrobot-v1' font ',13'
unset key
plot 1 with lines dt 2 lc rgb '#888888' title 'expert', 0 with lines dt 3 lc rgb '#888888' title 'random policy', \
  $d_2_0 using ($1*0.8770580193070292):2:3 with yerrorlines lw 2 pt 7 ps 1.1 lc rgb '#0072B2' title 'tril+dsfn@all-iterations', \
  $d_2_1 using ($1*0.9162603270741789):2:3 with yerrorlines lw 2 pt 5 ps 1.1 lc rgb '#D55E00' title 'tril+dsfn@no-constraint', \
  $d_2_2 using ($1*0.9572148803033617):2:3 with yerrorlines lw 2 pt 9 ps 1.1 lc rgb '#009E73' title 'tril+dsfn@noise', \
  $d_2_3 using ($1*1):2:3 with yerrorlines lw 2 pt 11 ps 1.1 lc rgb '#CC79A7' title 'tril+dsfn@pi0-bc', \
  $d_2_4 using ($1*1.0446975079232772):2:3 with yerrorlines lw 2 pt 13 ps 1.1 lc rgb '#E69F00' title 'tril+dsfn@pi0-uniform', \
  $d_2_5 using ($1*1.091392883061106):2:3 with yerrorlines lw 2 pt 15 ps 1.1 lc rgb '#56B4E9' title 'tril+dsfn@thesis', \
  $d_2_6 using ($1*1.140175425099138):2:3 with yerrorlines lw 2 pt 1 ps 1.1 lc rgb '#000000' title 'tril+dsfn@uniform-model'
unset multiplot
set output
