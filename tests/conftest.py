"""Settings for the whole suite.

Hypothesis' per-example deadline is off: a test asserts results, never speed
(speed is measured in bench/), and on a loaded 2-core machine a store write can
take longer than the default 200 ms without anything being wrong.
"""

from hypothesis import settings

settings.register_profile("cutpipe", deadline=None)
settings.load_profile("cutpipe")
