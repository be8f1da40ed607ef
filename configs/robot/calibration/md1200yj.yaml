# Written by `python -m jaxpallet.calibrate`; rerun it rather than editing by hand.
robot: md1200yj
written: '2026-12-13T07:56:04Z'
method: weighted least squares on relative energy errors, Levenberg-Marquardt with
  jax.jacfwd, logistic bounds (jaxpallet.calibrate)
data: '3-4-5 law of task ''paper'' (T = 3.5 s), 1000 midpoint samples; targets: Table
  11 mechanical, Table 16 total and dissipation'
cost: 5.757526012690175e-07
iterations: 4
fitted:
  bodies.turret_izz:
    value: 20.0
    unit: kg m^2
    source: calibrated
    bounds:
    - 5.0
    - 200.0
    prior:
    - 20.0
    - 10.0
  bodies.balancing_weight:
    value: 55.145893715484064
    unit: kg
    source: calibrated
    bounds:
    - 0.0
    - 150.0
  spring.preload:
    value: 3176.312578245538
    unit: N
    source: calibrated
    bounds:
    - 0.0
    - 10000.0
  drive.winding_resistance:
    value: 0.49659605515098965
    unit: ohm
    source: calibrated
    bounds:
    - 0.05
    - 5.0
residuals:
- joint: waist
  quantity: mechanical
  paper: 837.0672
  model: 875.647549
  error_pct: 4.608991
  weight: 0.0
- joint: waist
  quantity: total
  paper: 841.11
  model: 880.575604
  error_pct: 4.692086
  weight: 0.0
- joint: waist
  quantity: dissipation
  paper: 799.2
  model: 901.173501
  error_pct: 12.759447
  weight: 0.0
- joint: shoulder
  quantity: mechanical
  paper: 103.0638
  model: 103.069363
  error_pct: 0.005397
  weight: 1.0
- joint: shoulder
  quantity: total
  paper: 109.5
  model: 109.503067
  error_pct: 0.002801
  weight: 1.0
- joint: shoulder
  quantity: dissipation
  paper: 77.21
  model: 77.172659
  error_pct: -0.048363
  weight: 1.0
- joint: elbow
  quantity: mechanical
  paper: 104.6278
  model: 104.61722
  error_pct: -0.010112
  weight: 1.0
- joint: elbow
  quantity: total
  paper: 105.34
  model: 105.342852
  error_pct: 0.002708
  weight: 1.0
- joint: elbow
  quantity: dissipation
  paper: 17.925
  model: 17.942033
  error_pct: 0.095024
  weight: 1.0
