"""The musculo-skeletal system (Fig. 5, left): eight rigid segments in the sagittal
plane (:mod:`.segments`: layout, conventions, kinematics, eq. 10, 13, 14, 20, 21), the
map to MuJoCo's minimal coordinates (:mod:`.coords`), the ground (:mod:`.ground`, eq.
11, the terrain and the COP of eq. 22), the passive joint structures (:mod:`.passive`,
eq. 12), the Newton-Euler dynamics of the reference engine (:mod:`.dynamics`, eq. 10,
16-19) and the MJCF of the MuJoCo body (:mod:`.mjcf`).

Imports: :mod:`taga_mj.model.functions`, :mod:`taga_mj.config` and the base; never the
neural system.
"""
