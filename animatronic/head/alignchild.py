"""The head's alignment worker process: `python -m animatronic.head.alignchild PARENT_PID NICENESS`.

Started by `animatronic.head.aligner.Aligner` (see there: why a process of its own, what crosses
the boundary, how it ends), never by hand. A module of its own so that running it does not
re-import the module it runs (`aligner` is imported with the `animatronic.head` package).
"""

import sys

from animatronic.head.aligner import serve_requests

if __name__ == "__main__":
    serve_requests(int(sys.argv[1]), int(sys.argv[2]))
