# @package _global_
# A tiny run of the whole app for tests: population 8, 3 generations, few samples.
job: optimize
figures: true
runs:
  - {name: "3-4-5", trajectory: {law: poly345, samples: 200}}
  - name: "M0=5 smoke"
    trajectory: {law: fourier, M: 5, samples: 200}
    search: {preset: ga_paper, population_size: 8, max_generations: 3, stall_generations: 3, progress_every: 1}
