import sys

from seacam.cli import main

sys.exit(main())
