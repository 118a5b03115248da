"""What a person looks at (layer 6): the paper's figures (:mod:`.figures`, Figs. 6-14),
the report (:mod:`.report`), videos (:mod:`.render`) and the live viewer
(:mod:`.viewer`).

Imports: :mod:`taga_mj.studies` and everything below it.
"""
