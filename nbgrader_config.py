"""nbgrader settings of a course made from this collection.

``python -m helpers.course init COURSE_DIR`` copies this file into the course and appends the
course's own lines (its exchange, inside the course). The course directory holds
``source/<assignment>/`` (copies of notebooks/solutions/*.ipynb), and nbgrader makes ``release/``,
``submitted/``, ``autograded/`` and ``feedback/`` beside it (see "Teaching with this collection"
in the README).
"""

import os

c = get_config()  # noqa: F821 (nbgrader's config loader defines it)

c.CourseDirectory.course_id = "policy-gradients"

# Grading runs every notebook top to bottom. In fast mode (helpers.config) each run takes seconds
# to minutes. PG_GRADING_MODE counts only while nbgrader executes a notebook (autograde, validate),
# so a JupyterLab started in the course folder, which reads this file too, keeps its kernels in
# full mode. Grade with the class budgets: PG_GRADING_MODE=full nbgrader autograde ...
os.environ.setdefault("PG_GRADING_MODE", "fast")

# Seconds one cell may run before grading gives up on it (fast mode's slowest cell takes
# seconds; full mode's longest training cells take many minutes: raise it with
# --ExecutePreprocessor.timeout=3600 when grading in full mode).
c.ExecutePreprocessor.timeout = 120

# A check cell the student deleted is put back, scored 0 and named on the feedback page
# (helpers/course/preprocessors.py), after nbgrader has restored the check cells that are there.
c.Autograde.sanitize_preprocessors = [
    "nbgrader.preprocessors.ClearOutput",
    "nbgrader.preprocessors.DeduplicateIds",
    "nbgrader.preprocessors.OverwriteKernelspec",
    "nbgrader.preprocessors.OverwriteCells",
    "helpers.course.preprocessors.RestoreMissingChecks",
    "nbgrader.preprocessors.CheckCellMetadata",
]

# Feedback pages: long hints wrap inside their box, every image has alternative text.
c.GenerateFeedback.preprocessors = [
    "nbgrader.preprocessors.GetGrades",
    "nbconvert.preprocessors.CSSHTMLHeaderPreprocessor",
    "helpers.course.preprocessors.FeedbackStyle",
    "helpers.course.preprocessors.FigureAltText",
]

# Solutions for students (nbgrader generate_solution): the solution markers and the rubrics go,
# and the notebooks are not executed (students run them, in the mode they choose).
c.GenerateSolution.preprocessors = [
    "nbgrader.preprocessors.IncludeHeaderFooter",
    "nbgrader.preprocessors.LockCells",
    "nbgrader.preprocessors.ClearOutput",
    "nbgrader.preprocessors.ClearMarkScheme",
    "helpers.course.preprocessors.StripSolutionMarkers",
]

# nbgrader export: one row per question, with a "still to grade" flag (helpers/course/export.py).
c.ExportApp.plugin_class = "helpers.course.export.QuestionCsvExportPlugin"

# nbgrader zip_collect: submissions downloaded from a learning platform are named
# <student id>__<notebook>.ipynb, e.g. s1234__00_cartpole_environment.ipynb.
c.FileNameCollectorPlugin.named_regexp = r".*/(?P<student_id>[A-Za-z0-9.@-]+)__(?P<file_id>[^/]+\.ipynb)$"
