"""``python -m benchharness.reproduce.moscoso2012 RUN_DIR``."""

from . import main

raise SystemExit(main())
