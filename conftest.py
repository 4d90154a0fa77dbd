"""pytest setup shared by every package's unit tests (pytest.ini: testpaths catkin_ws/src).

Hypothesis: the ``ci`` profile (the default) draws the same examples on every run and sets
no per-example deadline, so a loaded CI machine can neither time a property test out nor
make it fail on one run and pass on the next; a property failure is then reproducible. To
search new examples, run ``pytest --hypothesis-profile=explore`` (random draws, 10x as
many examples).
"""
from hypothesis import settings

settings.register_profile('ci', deadline=None, derandomize=True, print_blob=True)
settings.register_profile('explore', deadline=None, max_examples=1000)
settings.load_profile('ci')
