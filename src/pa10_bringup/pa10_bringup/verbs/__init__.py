"""One module per verb of the `pa10` command; each defines ``register(parser)`` and imports what
its handlers use when they run (see pa10_bringup.cli)."""
