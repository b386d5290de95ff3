import sys

from hqts.cli import main

sys.exit(main())
