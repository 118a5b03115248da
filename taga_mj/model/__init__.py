"""The model (layer 2), equations only, in the two systems of the paper's Fig. 5: the
musculo-skeletal system (:mod:`.body`, eq. 10-19) and the neural system
(:mod:`.neural`, eq. 3-9 and 20-30), with the two nonlinearities f and 1 that both use
(:mod:`.functions`), the body as the neural system sees it (:mod:`.frame`:
:class:`~taga_mj.model.frame.BodyFrame`, Fig. 5's arrows from body to neurons), and
prescribed joint torques for runs without the neural system (:mod:`.torques`).

Nothing here steps time: the closed loop that integrates the two systems together is
:mod:`taga_mj.sim`. Imports: :mod:`taga_mj.config` and the base; :mod:`.neural` reads
the body (:mod:`.body`, :mod:`.frame`), the body never reads the neural system.
"""
