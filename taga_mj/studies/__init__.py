"""Many runs (layer 5): perturbation experiments (:mod:`.experiment`), parameter sweeps
(:mod:`.sweep`) on a worker pool (:mod:`.pool`) with a progress bar (:mod:`.progress`),
the CMA-ES search (:mod:`.tune`), and
the analyses that are experiments: robustness (:mod:`.robustness`, section 5), the
push-recovery map (:mod:`.pushmap`; both on the setup of :mod:`.common`), speed and entrainment curves (:mod:`.curves`), the
outcome's convergence with the step (:mod:`.convergence`), every reading of the printed
paper (:mod:`.readings`), every transcription doubt (:mod:`.transcriptions`) and the
ranked claims table (:mod:`.scorecard`).

Imports: :mod:`taga_mj.analysis` and everything below it.
"""
