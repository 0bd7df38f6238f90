"""One module per DVC stage plus the Typer CLI.

``import socialnav`` comes first: it pins the CPU float path before numpy or torch is imported
(``socialnav.floatpath``), in the ``socialnav`` command and in every stage.
"""

import socialnav  # noqa: F401  (pins the float path)
