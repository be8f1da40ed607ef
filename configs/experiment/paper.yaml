# @package _global_
# The paper's comparison (Table 16, Figures 19-26): 3-4-5, M0 = 8 and M0 = 600 with the
# paper's GA settings, and M0 = 8 and M0 = 600 with the strongest search for each order
# (hybrid: CMA-ES then L-BFGS at 33 dimensions; gradient: L-BFGS with continuation at
# 3585, where CMA-ES stalls).  `make run` runs this.
job: optimize
runs:
  - {name: "3-4-5", trajectory: poly345}
  - {name: "M0=8 ga_paper", trajectory: {law: fourier, M: 8}, search: ga_paper}
  - {name: "M0=600 ga_paper", trajectory: {law: fourier, M: 600}, search: ga_paper}
  - {name: "M0=8 hybrid", trajectory: {law: fourier, M: 8}, search: hybrid}
  - {name: "M0=600 gradient", trajectory: {law: fourier, M: 600}, search: gradient}
