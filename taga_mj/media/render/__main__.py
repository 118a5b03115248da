"""``python -m taga_mj.media.render RUN_DIR OUT``: a render in this process
(:func:`.encoder.module_main`; :func:`.encoder.render` starts it with another OpenGL back
end)."""

import sys

from .encoder import module_main

if __name__ == "__main__":
    sys.exit(module_main())
