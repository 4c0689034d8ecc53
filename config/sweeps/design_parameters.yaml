# The paper's design-parameter study (Section 4.2, Fig. 4): a standard 2000 m case, then each
# of the five design parameters changed in turn, in the direction the paper recommends.
# The paper gives neither the standard values of top drift and WOB nor the size of any
# change: the values below are our assumptions (docs/sweeps.md).
name: design_parameters
description: >
  Influence of the design parameters (paper Section 4.2, Fig. 4): the standard 2000 m case
  (vessel offset 40 m = 2 % of depth, WOB 100 kN; our assumptions), then thicker riser wall,
  less top drift, fewer buoyancy modules, less WOB and more top tension, one at a time.
base: paper_2000m.yaml
set:
  vessel.offset_x: 40.0              # m, standard top drift: 2 % of the sea depth (assumed)
  drillstring.weight_on_bit: 1.0e5   # N, standard WOB 100 kN (assumed; the paper gives none)
mode: one_at_a_time
standard_label: standard
parameters:
  riser.wall_thickness: {values: [0.0254], labels: ["thicker wall (19.1 -> 25.4 mm)"]}
  vessel.offset_x: {values: [20.0], labels: ["less top drift (40 -> 20 m)"]}
  riser.buoyancy_factor: {values: [0.8], labels: ["fewer buoyancy modules (0.9 -> 0.8)"]}
  drillstring.weight_on_bit: {values: [5.0e4], labels: ["less WOB (100 -> 50 kN)"]}
  riser.top_tension_ratio: {values: [1.4], labels: ["more top tension (1.2 -> 1.4)"]}
analysis:
  type: simulate
  duration_periods: 100
  window_periods: 20
