# The paper's 2000 m drillstring-riser system in a drilling (operating) condition.
#
# Pipes, flex joints, fluids, contact and waves are the paper's (Table 1; the readings
# these rest on are in docs/model.md). Three groups of values are changed, each because
# the paper's own case is not a drillable one (flex joints ~8 deg / ~14 deg at zero offset,
# top tension 1.17 MN below the API RP 16Q minimum of 1.78 MN) -- see docs/operability.md:
#   * riser top tension: ratio 2.0 -> 2.62 MN, above the API RP 16Q §3.3 minimum top
#     tension of this stack-up and mud (2.20 MN with N = 6, n = 1, R_f = 0.9,
#     f_wt = 1.05, f_bt = 0.96: assessments/limits.py);
#   * buoyancy: modules between 30 m and 1850 m above the mudline (bare joints above the
#     LMRP and in the top 150 m below the tensioner ring and through the splash zone; an
#     assumption: the lengths are a choice, not a rig's data);
#   * current: 0.5 m/s tidal part at the surface (+ 0.03 x 5 m/s wind part = 0.65 m/s),
#     an operating current chosen so that both flex joints are within the drilling mean
#     limit of 2 deg (API RP 16Q) at zero offset with margin (static: ~0.7 deg / ~0.8 deg).
# Everything else, including the drillstring (top tension ratio 1.0, no weight on bit),
# is the paper's.
name: deepwater_2000m_operational
water_depth: 2000.0          # m (paper)
gravity: 9.81                # m/s^2
riser:
  outer_diameter: 0.5334     # m (paper)
  wall_thickness: 0.0191     # m (paper)
  density: 7850.0            # kg/m^3 (paper)
  youngs_modulus: 210.0e9    # Pa (paper)
  yield_strength: 552.0e6    # Pa (X80; the paper gives none)
  top_tension_ratio: 2.0     # chosen: 2.62 MN >= API RP 16Q minimum 2.20 MN
  buoyancy_factor: 0.9       # paper: module uplift / bare joint weight in seawater
  buoyancy_bottom: 30.0      # m above the mudline (chosen: bare joints above the LMRP)
  buoyancy_top: 1850.0       # m above the mudline (chosen: top 150 m bare)
  upper_joint_stiffness: 5.0e6   # N m/rad (paper)
  lower_joint_stiffness: 7.3e6   # N m/rad (paper)
drillstring:
  enabled: true
  outer_diameter: 0.1492     # m (paper)
  wall_thickness: 0.00917    # m (paper)
  density: 7850.0            # kg/m^3 (paper)
  youngs_modulus: 210.0e9    # Pa (paper)
  top_tension_ratio: 1.0     # paper: hook load / submerged weight
  weight_on_bit: 0.0         # N (the paper gives no value)
  rpm: 60.0                  # rev/min (the paper gives none)
  bit_amplitude: 0.02        # m (paper)
contact:
  stiffness: 1.8e7           # N/m per m (paper: 18000 kN/m, read as per unit length)
  friction: 0.05             # paper
fluids:
  seawater_density: 1050.0   # kg/m^3 (paper)
  mud_density: 1200.0        # kg/m^3 (paper)
  drag_coefficient: 0.7      # paper
  inertia_coefficient: 2.0   # paper
environment:
  current:
    surface_speed: 0.5       # m/s, chosen operating current (paper: 1.2 + wind part)
    direction: 0.0           # deg, travelling east
    wind_factor: 0.03        # paper
    latitude: 20.0           # deg (the paper gives none)
  wave:
    height: 3.0              # m (paper; Table 1 "amplitude", used as H in Eq. 3)
    period: 9.0              # s (paper)
    direction: 0.0           # deg
  wind:
    speed: 5.0               # m/s (paper)
    direction: 0.0           # deg
vessel:
  offset_x: 0.0              # m
  offset_y: 0.0              # m
mesh:
  element_length: 10.0       # m
time:
  step: 0.1                  # s
  duration_periods: 100      # paper: 100 wave periods
  window_periods: 20         # paper: last 20 analysed
