# The paper's GA settings (Table 13) on evosax's SimpleGA. MATLAB's ga differs in detail
# (3 elites kept unchanged, scattered crossover): here half the population are parents,
# uniform crossover at 0.8 and Gaussian mutation shrinking linearly to 0 (MATLAB's
# mutationgaussian with Shrink = 1). The best energy is archived, so it never rises.
name: ga_paper
strategy: SimpleGA
population_size: 50          # PopulationSize
max_generations: 200         # Generations
stall_generations: 150       # StallGenLimit
function_tolerance: 1.0e-6   # MATLAB's default FunctionTolerance, relative
fitness_limit: 1.0e-6        # FitnessLimit, J
init: poly345                # initial population around the 3-4-5 path
init_std: 0.05
mutation_std: 0.05
mutation_shrink: 1.0
crossover_rate: 0.8
elite_ratio: 0.5
progress_every: 20
