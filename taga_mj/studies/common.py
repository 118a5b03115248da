"""What the analyses that settle a gait and vary it share (:class:`Setup`): the
configuration, its overrides, the scheme its runs are simulated on, and the start on
the limit cycle. :mod:`.pushmap` and :mod:`.robustness` add their own fields to it."""

from __future__ import annotations

import dataclasses

from ..config.load import load_config
from ..config.params import Config
from ..sim.engines.factory import Scheme


@dataclasses.dataclass(frozen=True)
class Setup:
    """What every evaluation of a study shares.

    Fields:
      config: a named configuration or a TOML file.
      settle: the walk from list K to the limit cycle [s] (the start of the runs that
        begin there).
      scheme: how every run is simulated (:class:`~taga_mj.sim.engines.factory.Scheme`;
        default the default scheme, the configuration's switching).
      sets: ``group.name=value`` overrides of ``config`` (``taga-mj --set``), e.g. a
        misreading of the scorecard; the scheme's switching and rk apply after them.
    """

    config: str = "default"
    settle: float = 20.0
    scheme: Scheme = Scheme()
    sets: tuple[str, ...] = ()

    def load(self) -> Config:
        """The configuration every evaluation starts from: ``config`` with ``sets`` and
        the scheme's overrides."""
        return load_config(self.config, [*self.sets, *self.scheme.sets()])

    def engine(self, cfg: Config):
        """The engine of an evaluation of ``cfg`` (a configuration from :meth:`load`)."""
        return self.scheme.make_engine(cfg)
