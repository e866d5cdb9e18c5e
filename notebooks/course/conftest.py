"""pytest (nbval, --doctest-modules) over the course: only the source notebooks run.

nbgrader_config.py is not a module to import (it needs nbgrader's get_config), this
file is not one to doctest (as a module named conftest it clashes with tests/), and
the folders that nbgrader writes (release/, submitted/, autograded/, feedback/) are
course data, not part of the repository (see .gitignore). The source notebooks with
their solutions and hidden tests run top to bottom like any other notebook.
"""

collect_ignore = ["conftest.py", "nbgrader_config.py"]
collect_ignore_glob = ["release/*", "submitted/*", "autograded/*", "feedback/*",
                       "exchange/*"]
