import sys

from shadowrl.cli import main

sys.exit(main())
