# The paper's sea-depth study (Section 4.1, Fig. 3): the Table 1 case at 200, 1000 and 2000 m.
# Each depth has its own case file, so the case files are the varied thing (`cases:`);
# they differ only in name and water_depth, so varying `water_depth: [200, 1000, 2000]` on
# one base gives the same cases (same case ids). See docs/sweeps.md.
name: sea_depth
description: >
  Influence of sea depth (paper Section 4.1, Fig. 3): the paper's Table 1 case at 200, 1000
  and 2000 m sea depth, time domain, envelopes over the last 20 of 100 wave periods.
cases:
  - {file: paper_200m.yaml, label: 200 m}
  - {file: paper_1000m.yaml, label: 1000 m}
  - {file: paper_2000m.yaml, label: 2000 m}
mode: factorial
analysis:
  type: simulate
  duration_periods: 100      # paper: 100 wave periods simulated
  window_periods: 20         # paper: the last 20 analysed
outputs:
  quantities: all
  series: all
