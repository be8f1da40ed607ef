"""The MD1200-YJ model: robot parameters, kinematics, Lagrangian dynamics, friction,
spring, motor and energy, and the task (poses, duration, payload)."""
