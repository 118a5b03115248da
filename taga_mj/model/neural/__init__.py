"""The neural system (Fig. 5, right): the sensory block (:mod:`.sensory`: COG, COP, the
global angle, contact signals and global states, eq. 5, 20-28), the rhythm generator
(:mod:`.rhythm`: 14 neurons, eq. 8, with the couplings of eq. 27), the motor commands
(:mod:`.motor`: eq. 9, 15, 29, 30) and the composed controller (:mod:`.controller`:
the whole neural system at one instant, the Controller protocol for Python).

Imports: the body as the neural system sees it (:mod:`taga_mj.model.frame`,
:mod:`taga_mj.model.body`), :mod:`taga_mj.model.functions`, :mod:`taga_mj.config` and
the base.
"""
