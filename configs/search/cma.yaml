# CMA-ES from evosax: full covariance up to 400 dimensions (M <= 68), separable above.
name: cma
strategy: auto_cma
population_size: 50
max_generations: 2000
stall_generations: 300
function_tolerance: 1.0e-7
fitness_limit: 1.0e-6
init: poly345
init_std: 0.05               # sigma0, in scaled decision units
max_full_cma_dim: 400
progress_every: 200
