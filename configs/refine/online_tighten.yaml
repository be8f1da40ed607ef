# The online planner's tightening (jaxpallet.Planner, a call with obstacles whose answer the
# dense check finds breaking a limit): a short refinement of that answer at the smallest
# width, the broken bound (most often the cell's margin, by a fraction of a millimetre)
# tightened by what it lacked. Run where the time left to the deadline allows it; where the
# answer still breaks a limit, the call returns a polynomial law that clears the cell.
sign_widths: [0.01]
abs_widths: [0.01]
iterations: 20
memory: 30        # the online refinements' (one compiled program)
tolerance: 1.0e-9  # on |∇ merit|, merit = E / E0 (+ penalties): energy in units of the start's, per unit of z
al_rounds: 2
