"""The particle solver: weakly compressible SPH (Monaghan 1994; Panizzo 2004), docs/physics.md, "SPH model".

kernels.py (smoothing kernels), neighbours.py (sorted cells), particles.py (the initial
lattice, walls and box), forces.py (all pair sums in one pass), trajectory.py
(prescribed box motion), solver.py (the step).
"""
