#!/bin/sh
# Reproduces the physical mode's calibration shipped in vehicles/serial.ini and
# vehicles/prototype.ini from the measured numbers of the thesis's two vehicle tests
# (vehicles/thesis_tests.csv): ONE foot brake valve and ONE relay valve for both vehicles
# (thesis section 5.1.2.1); per vehicle only what the thesis names as differing (the pipe
# lengths, whose split between circuits it does not give; the friction of the prototype's
# front line; its worn linings were tried: 41 +- 71 mm stroke, undetermined, and
# front_chamber.stroke_max is the thesis mode's too, so left at 36 mm) and the test's own pedal application (ramp time and start, unknown: "press the
# brake pedal at full stroke immediately").  It starts near an earlier run's result: from
# the uncalibrated values (the thesis's orifice areas, half the 12x1.5 tube as front line,
# a 0.2 s pedal) BOBYQA stops in a local minimum with the prototype's port 22 0.26 s late.
# It prints every target's residual and the fitted values with their uncertainty; copy those
# into the vehicle files and the pedal_time / pedal_delay rows of thesis_tests.csv.
# usage: vehicles/calibrate.sh [path/to/airbrake]   (about 2 min)
set -eu
ab=${1:-./build/airbrake}
here=$(dirname "$0")
exec "$ab" fit --targets "$here/thesis_tests.csv" --maxeval 800 \
  --set fbv.inlet_area=19mm2 --set relay.inlet_area=23.5mm2 \
  --set serial:front_line.length=7.4m --set prototype:front_line.length=4.3m \
  --set serial:rear_line.length=3.6m --set prototype:rear_line.length=1.4m \
  --set prototype:front_line.k_minor=20 \
  --set serial:pedal.time=0.07s --set prototype:pedal.time=0.18s --set prototype:pedal.delay=0.027s \
  --free fbv.inlet_area=5mm2..80mm2 --free relay.inlet_area=10mm2..150mm2 \
  --free serial:pedal.time=0.02..0.3 --free prototype:pedal.time=0.02..0.3 \
  --free serial:pedal.delay=0..0.1 --free prototype:pedal.delay=0..0.1 \
  --free serial:front_line.length=1..20 --free prototype:front_line.length=1..30 \
  --free serial:rear_line.length=0.5..15 --free prototype:rear_line.length=0.5..15 \
  --free prototype:front_line.k_minor=0..50
