"""``python -m taga_mj.studies.tune``: the command line (:func:`.command.main`); the
search's classes are pickled by the names of their own modules."""

import sys

from .command import main

if __name__ == "__main__":
    sys.exit(main())
