# The seed paper's case (Table 1) at 1000 m sea depth.
# Readings of the paper that these values rest on are in docs/model.md.
name: paper_1000m
water_depth: 1000.0          # m, wellhead to sea surface
gravity: 9.81                # m/s^2
riser:
  outer_diameter: 0.5334     # m
  wall_thickness: 0.0191     # m
  density: 7850.0            # kg/m^3
  youngs_modulus: 210.0e9    # Pa
  yield_strength: 552.0e6    # Pa (X80; the paper gives none)
  top_tension_ratio: 1.2     # top tension / total submerged weight
  buoyancy_factor: 0.9       # module uplift / bare joint weight in seawater
  buoyancy_density: 500.0    # kg/m^3 syntactic foam (the paper gives none; modules add mass)
  buoyed_hydrodynamic_diameter: 0.5334  # m: the paper's Morison loads use the riser OD
                             # (Eq. 5); 0 gives the module diameter (docs/model.md)
  upper_joint_stiffness: 5.0e6   # N m/rad
  lower_joint_stiffness: 7.3e6   # N m/rad
drillstring:
  enabled: true
  outer_diameter: 0.1492     # m
  wall_thickness: 0.00917    # m
  density: 7850.0            # kg/m^3
  youngs_modulus: 210.0e9    # Pa
  top_tension_ratio: 1.0     # hook load / submerged weight (before weight on bit)
  weight_on_bit: 0.0         # N (the paper gives no value)
  rpm: 60.0                  # rev/min (the paper gives none)
  bit_amplitude: 0.02        # m
  end_condition: rig         # on through the BOP stack into the casing and up through the
                             # diverter to the rotary table (docs/model.md); "paper" clamps
                             # it vertical at the flex joints (Eq. 12 read literally)
contact:
  stiffness: 1.8e7           # N/m per m (18000 kN/m, read as per unit length)
  friction: 0.05
fluids:
  seawater_density: 1050.0   # kg/m^3
  mud_density: 1200.0        # kg/m^3
  drag_coefficient: 0.7
  inertia_coefficient: 2.0
environment:
  current:
    surface_speed: 1.2       # m/s, power-law part; + 0.03 x 5 m/s wind part = 1.35 m/s
    direction: 0.0           # deg, travelling east
    wind_factor: 0.03
    latitude: 20.0           # deg (the paper gives none)
  wave:
    height: 3.0              # m (Table 1 "amplitude", used as H in Eq. 3)
    period: 9.0              # s
    direction: 0.0           # deg
  wind:
    speed: 5.0               # m/s
    direction: 0.0           # deg
vessel:
  offset_x: 0.0              # m
  offset_y: 0.0              # m
mesh:
  element_length: 10.0       # m
time:
  step: 0.025                # s: the drillstring rattles at 1000 m (see docs/model.md)
  duration_periods: 100      # paper: 100 wave periods
  window_periods: 20         # paper: last 20 analysed
