# Every order on its own, cold-started from the 3-4-5 path (as the paper's Figure 18).
defaults:
  - default
  - _self_

warm_start: false
