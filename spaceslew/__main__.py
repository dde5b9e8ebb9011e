import sys

from spaceslew.cli import main

sys.exit(main())
