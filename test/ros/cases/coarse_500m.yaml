# A coarse, quickly settling case for the live-node tests (not a physical design case).
# 500 m water depth, 25 m elements, light current, no waves, heavy structural damping and
# a slow offset filter so a step in offset settles to the static solution in ~100 s.
name: coarse_500m_test
water_depth: 500.0
drillstring:
  enabled: true
  bit_amplitude: 0.0
environment:
  current:
    surface_speed: 0.3
    wind_factor: 0.03
  wave:
    height: 0.0
    period: 9.0
  wind:
    speed: 0.0
vessel:
  max_speed: 2.0
mesh:
  element_length: 25.0
time:
  step: 0.2
damping:
  ratio: 0.3
