"""``python -m maglev_design`` runs the ``maglev`` command."""

from maglev_design.cli.app import main

main()
