"""One run read (layer 4): gait events and metrics (:mod:`.gait`), a stored run
(:mod:`.run`), the clinical conventions (:mod:`.clinical`), cycles, profiles, peaks and
phases (:mod:`.cycles`), the run re-simulated at the step for the GRF peaks
(:mod:`.resim`), the gait analysis (:mod:`.gait_analysis`), the human data
(:mod:`.human`) and the comparison with it (:mod:`.comparison`), the paper's claims of
sections 5 and 6 (:mod:`.claims`), the limit cycle's Floquet multipliers
(:mod:`.floquet`), the engines cross-validated (:mod:`.crossval`) and the diagnostic
scenarios of the tests (:mod:`.checks`).

Imports: :mod:`taga_mj.sim` and everything below it.
"""
