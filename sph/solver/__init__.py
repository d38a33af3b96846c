"""The solver proper: particles, neighbours, pair loops (template + renderer), backends, EOS, integrator.

It knows nothing of any scene: a scene fills :class:`sph.solver.particles.Particles`.
"""
