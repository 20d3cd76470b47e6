"""``python -m tetherdyn``: the same as the ``tetherdyn`` command."""

from .cli import main

main()
