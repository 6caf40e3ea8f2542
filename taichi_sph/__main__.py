"""``python -m taichi_sph`` is the ``taichi-sph`` command."""
import sys

from .cli import main

sys.exit(main())
