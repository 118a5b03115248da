"""The engines: what they share around the one loop (:mod:`.common`), the reference
Newton-Euler engine of the paper's Appendix (:mod:`.reference`, eq. 10-19), the MuJoCo
engine (:mod:`.mujoco`), and the factory from names to engines (:mod:`.factory`).

Imports: the rest of :mod:`taga_mj.sim` and everything below it.
"""
