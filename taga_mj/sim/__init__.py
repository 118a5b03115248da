"""The interaction of the two systems, simulated (layer 3): the run state and the
Controller and Engine protocols (:mod:`.state`), the switches located inside a step
(:mod:`.switching`), the one closed loop in compiled code (:mod:`.loop`: body,
controller and ground latches stepped together, RK4 or Runge-Kutta-Gill as in section
4.6; the same loop on an error-controlled step, :mod:`.adaptive`), perturbations as data (:mod:`.schedule`), runs (:mod:`.simulate`) and the two
engines that turn forces into motion (:mod:`.engines`).

Imports: :mod:`taga_mj.model`, :mod:`taga_mj.config` and the base.
"""
