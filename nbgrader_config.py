"""nbgrader settings for a course made from this collection: copy this file into the course directory.

The course directory holds ``source/<assignment>/`` (copies of notebooks/solutions/*.ipynb),
and nbgrader makes ``release/``, ``submitted/``, ``autograded/`` and ``feedback/`` beside it
(see "Teaching with this collection" in the README).
"""

import os

c = get_config()  # noqa: F821 (nbgrader's config loader defines it)

c.CourseDirectory.course_id = "policy-gradients"

# Grading runs every notebook top to bottom. Fast mode (helpers.config) keeps each run to
# seconds or minutes; remove this line to grade with the class budgets (PG_MODE=full).
os.environ.setdefault("PG_MODE", "fast")

# Seconds one cell may run before grading gives up on it (fast mode's slowest cell takes
# seconds; full mode's longest training cells take many minutes: raise it with PG_MODE=full).
c.ExecutePreprocessor.timeout = 120
