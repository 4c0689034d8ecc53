# WITS level 0 items published by `drillriser wits-bridge` (--mapping config/wits.yaml).
#
# units: the rig's WITS unit setting. metric: hook load, weight on bit and tensioner load in
# kdaN (the WITS dictionary's KDN), mud density in kg/m3 (KGM3); imperial: klbf (KLB) and
# ppg (PPG); rotary speed in rpm in both. An item's own `unit` wins over the setting
# (N, kN, daN, kdaN, lbf, klbf, tf | rpm | kg/m3, g/cm3, sg, ppg, lb/ft3).
# range: accepted values in SI units (N, rev/min, kg/m3); a value outside is rejected.
# Item codes are RRII (record, item) of the public WITS dictionary, record 01 (time based).
units: metric
items:
  hook_load:             # -> drilling/hook_load [N]
    code: "0114"         # HKLA hookload (avg)
    range: [0.0, 2.0e7]
  weight_on_bit:         # -> drilling/weight_on_bit [N]
    code: "0116"         # WOBA weight on bit (surface, avg)
    range: [-1.0e5, 2.0e6]
  rotary_speed:          # -> drilling/rotary_speed [rev/min]
    code: "0120"         # RPMA rotary speed (surface, avg)
    range: [0.0, 400.0]
  mud_density:           # -> drilling/mud_density [kg/m3]
    code: "0132"         # MDIA mud density in (avg); 0131 is mud density out
    range: [500.0, 3000.0]
  tensioner_load:        # -> riser/tensioner_load [N]
    code: "0141"         # no standard WITS item: record 01 spare 1 by default; set the
    range: [0.0, 3.0e7]  # code (and unit) your data acquisition system sends it as
