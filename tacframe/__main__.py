import sys

from tacframe.cli import main

sys.exit(main())
