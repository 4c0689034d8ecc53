"""Sub-commands of the ``drillriser`` command line (one module each, discovered by name)."""
