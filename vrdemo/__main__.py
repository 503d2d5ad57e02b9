import sys

from .cli import main

if __name__ == "__main__":          # not when a worker process (vrdemo.batch) imports it again
    sys.exit(main())
