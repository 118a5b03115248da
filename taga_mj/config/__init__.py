"""The parameters (layer 1): every number of the paper's Appendix, lists J(a)-(f) and
K, in dataclasses named after its symbols (:mod:`.params`: the paper's values, their
validation and overrides), the named configurations and TOML files (:mod:`.load`), and
the packed parameter vector the compiled loop reads (:mod:`.packing`). The shipped
configurations are in ``configs/``, the shipped experiments in ``experiments/``.

Imports: the base (:mod:`taga_mj.errors`) only.
"""
